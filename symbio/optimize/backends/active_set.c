/* symbio: the per-frame QPs of static optimization (p = 2) by a primal–dual active-set
 * method (Hintermüller–Ito–Kunisch), in C, batched over frames.
 *
 * Every frame k is   min ½ zᵀ diag(h) z + gᵀ z   s.t.  A z = b,  lo ≤ z ≤ hi
 * (h ≥ 0; A is nr × nz, row-major; lo/hi may be ±inf). With the variables of the active set
 * X fixed at their bounds, the free ones split into P (h > 0) and Z (h = 0: the natural
 * form's multipliers λ̃). Eliminating P (z_P = −(g_P + A_Pᵀν) / h_P) leaves
 *
 *     [ −S    A_Z ] [ ν   ]   [ b − A_X z_X + A_P W g_P ]      S = A_P W A_Pᵀ,  W = diag(1/h_P)
 *     [ A_Zᵀ   0  ] [ z_Z ] = [ −g_Z                    ]
 *
 * an (nr + |Z|)² system (nr² in the joint form), solved by Gaussian elimination with partial
 * pivoting. The point is accepted when the free variables keep their bounds and the
 * multipliers grad = h z + g + Aᵀν of the fixed ones have the right sign (≥ 0 at a lower
 * bound, ≤ 0 at an upper one): then it satisfies the KKT conditions, i.e. it is the optimum.
 * Otherwise a fixed bound stays active iff its multiplier has the right sign and a free
 * variable out of its box is fixed at the violated bound — every such change at once for
 * the first SINGLE_FROM iterations, then only the most violated one (the simultaneous
 * step can cycle on problems whose KKT matrix is not an M-matrix). A frame is reported unsolved
 * (ok = 0) when its system is singular (relative pivot ≤ 1e-13), its set stops changing or
 * it is still pending after max_iter iterations: the caller solves it by other means.
 *
 * The same method, the same certificate and the same update as symbio's NumPy version
 * (symbio/optimize/backends/active_set.py); each frame depends on its own data only.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dense.h"

enum { FREE = 0, AT_LO = 1, AT_HI = 2, ELIM = 3 };

/* from this iteration on, one index changes per iteration */
#define SINGLE_FROM 8

/* The iterations of one frame on (h, g, A: nr × nz with row stride lda, b, lo, hi), from the
 * sets in state (variables marked ELIM are left out: eliminated beforehand). z gets the last
 * iterate; returns 1 for a certified frame. Workspace: zidx (nz), M ((nr + nz)²), r
 * (nr + nz), grad (nz). */
static int hik(long nz, long nr, long lda, const double *hk, const double *gk,
               const double *Ak, const double *bk, const double *lk, const double *uk,
               double btol, long max_iter, signed char *state, double *zk, long *iters,
               long *zidx, double *M, double *r, double *grad)
{
    for (long it = 1; it <= max_iter; ++it) {
        *iters = it;
        long nZ = 0;
        for (long j = 0; j < nz; ++j)
            if (state[j] == FREE && !(hk[j] > 0.0)) zidx[nZ++] = j;
        const long n = nr + nZ;
        memset(M, 0, sizeof(double) * (size_t)(n * n));
        for (long i = 0; i < nr; ++i) r[i] = bk[i];
        for (long j = 0; j < nz; ++j) {
            if (state[j] == ELIM) continue;
            if (state[j] != FREE) {
                const double zx = state[j] == AT_LO ? lk[j] : uk[j];
                for (long i = 0; i < nr; ++i) r[i] -= Ak[i * lda + j] * zx;
            } else if (hk[j] > 0.0) {
                const double w = 1.0 / hk[j], gw = gk[j] * w;
                for (long i = 0; i < nr; ++i) {
                    const double aw = Ak[i * lda + j] * w;
                    if (aw == 0.0) continue;
                    r[i] += Ak[i * lda + j] * gw;
                    for (long c = 0; c <= i; ++c) M[i * n + c] -= aw * Ak[c * lda + j];
                }
            }
        }
        for (long i = 0; i < nr; ++i)
            for (long c = 0; c < i; ++c) M[c * n + i] = M[i * n + c];
        for (long t = 0; t < nZ; ++t) {
            const long j = zidx[t];
            for (long i = 0; i < nr; ++i) {
                M[i * n + nr + t] = Ak[i * lda + j];
                M[(nr + t) * n + i] = Ak[i * lda + j];
            }
            r[nr + t] = -gk[j];
        }
        if (!solve_dense(n, M, r)) {  /* singular: left to the caller */
            for (long j = 0; j < nz; ++j) if (state[j] != ELIM) zk[j] = NAN;
            return 0;
        }
        /* z and the multipliers grad = h z + g + Aᵀν */
        double gscale = 1.0;
        int finite = 1;
        long t = 0;
        for (long j = 0; j < nz; ++j) {
            if (state[j] == ELIM) { grad[j] = 0.0; continue; }
            double at = 0.0;
            for (long i = 0; i < nr; ++i) at += Ak[i * lda + j] * r[i];
            double zj;
            if (state[j] == AT_LO) zj = lk[j];
            else if (state[j] == AT_HI) zj = uk[j];
            else if (hk[j] > 0.0) zj = -(gk[j] + at) / hk[j];
            else zj = r[nr + t++];
            zk[j] = zj;
            grad[j] = hk[j] * zj + gk[j] + at;
            if (!isfinite(zj)) finite = 0;
            if (fabs(grad[j]) > gscale) gscale = fabs(grad[j]);
        }
        /* the certificate */
        int good = finite;
        for (long j = 0; j < nz && good; ++j) {
            if (state[j] == ELIM) continue;
            if (state[j] == FREE) good = zk[j] >= lk[j] - btol && zk[j] <= uk[j] + btol;
            else if (state[j] == AT_LO) good = grad[j] >= -btol * gscale;
            else good = grad[j] <= btol * gscale;
        }
        if (good) return 1;
        if (!finite) return 0;
        /* the update: every violated index at once (the primal–dual active-set step);
         * after SINGLE_FROM iterations only the most violated one, which breaks the
         * cycles the simultaneous step can enter on problems that are not M-matrices */
        int changed = 0;
        long worst = -1;
        double worst_v = 0.0;
        signed char worst_s = FREE;
        for (long j = 0; j < nz; ++j) {
            if (state[j] == ELIM) continue;
            const int fl = isfinite(lk[j]), fh = isfinite(uk[j]);
            const int nlo = fl && ((state[j] == AT_LO && grad[j] > 0.0)
                                   || (state[j] == FREE && zk[j] < lk[j]));
            const int nhi = !nlo && fh && ((state[j] == AT_HI && grad[j] < 0.0)
                                           || (state[j] == FREE && zk[j] > uk[j]));
            const signed char s = nlo ? AT_LO : (nhi ? AT_HI : FREE);
            if (s == state[j]) continue;
            if (it < SINGLE_FROM) { state[j] = s; changed = 1; continue; }
            /* violation: a free variable's distance out of its box, or a fixed one's
             * multiplier of the wrong sign (relative to the gradients' scale) */
            double v = state[j] == FREE ? (nlo ? lk[j] - zk[j] : zk[j] - uk[j])
                                        : fabs(grad[j]) / gscale;
            if (worst < 0 || v > worst_v) { worst = j; worst_v = v; worst_s = s; }
        }
        if (worst >= 0) { state[worst] = worst_s; changed = 1; }
        if (!changed) return 0;
    }
    return 0;
}

/* Eliminate the free variables of zero cost and no bounds (the natural form's λ̃, the set
 * E) from frame k before iterating: with Householder reflections Qᵀ A_E = [R; 0] (R L × L,
 * L = |E| < nr), the rows L.. of Qᵀ (A z = b) do not involve z_E, and the multipliers
 * ν = Q [w; μ] with Rᵀ w = −g_E satisfy A_Eᵀ ν = −g_E for every μ. What is left is the same
 * QP over the other variables with (nr − L) rows, T = (Qᵀ A)[L:], (Qᵀ b)[L:] and the
 * gradient g + (Qᵀ A)[:L]ᵀ w; afterwards R z_E = (Qᵀ b)[:L] − (Qᵀ A)[:L, others] z.
 * Returns 0 (nothing eliminated) when E is empty or R is (nearly) singular. */
static long eliminate(long nz, long nr, const double *hk, const double *gk, const double *Ak,
                      const double *bk, const double *lk, const double *uk, long *eidx,
                      double *T, double *qb, double *gt, double *w)
{
    long L = 0;
    for (long j = 0; j < nz; ++j)
        if (!(hk[j] > 0.0) && hk[j] == 0.0 && !isfinite(lk[j]) && !isfinite(uk[j])
            && lk[j] < 0.0 && uk[j] > 0.0)
            eidx[L++] = j;
    if (L == 0 || L >= nr) return 0;
    memcpy(T, Ak, sizeof(double) * (size_t)(nr * nz));
    memcpy(qb, bk, sizeof(double) * (size_t)nr);
    double scale = 0.0;
    for (long i = 0; i < nr * nz; ++i) if (fabs(T[i]) > scale) scale = fabs(T[i]);
    for (long k = 0; k < L; ++k) {
        const long c = eidx[k];
        double norm = 0.0;
        for (long i = k; i < nr; ++i) norm += T[i * nz + c] * T[i * nz + c];
        norm = sqrt(norm);
        if (!(norm > 1e-12 * scale)) return 0;
        const double alpha = T[k * nz + c] > 0.0 ? -norm : norm;
        /* v = x − α e_k: v0 here, the rest still in column c below row k */
        const double v0 = T[k * nz + c] - alpha;
        double vv = v0 * v0;
        for (long i = k + 1; i < nr; ++i) vv += T[i * nz + c] * T[i * nz + c];
        /* apply H = I − 2 v vᵀ / vᵀv to the other columns of T and to qb */
        for (long j = 0; j < nz; ++j) {
            if (j == c) continue;  /* the pivot column last: it holds v */
            double dot = v0 * T[k * nz + j];
            for (long i = k + 1; i < nr; ++i) dot += T[i * nz + c] * T[i * nz + j];
            if (dot == 0.0) continue;
            const double f = 2.0 * dot / vv;
            T[k * nz + j] -= f * v0;
            for (long i = k + 1; i < nr; ++i) T[i * nz + j] -= f * T[i * nz + c];
        }
        {
            double dot = v0 * qb[k];
            for (long i = k + 1; i < nr; ++i) dot += T[i * nz + c] * qb[i];
            const double f = 2.0 * dot / vv;
            qb[k] -= f * v0;
            for (long i = k + 1; i < nr; ++i) qb[i] -= f * T[i * nz + c];
        }
        T[k * nz + c] = alpha;
        for (long i = k + 1; i < nr; ++i) T[i * nz + c] = 0.0;
    }
    /* Rᵀ w = −g_E (forward substitution; R = T[0:L, eidx], upper triangular) */
    for (long k = 0; k < L; ++k) {
        double sum = -gk[eidx[k]];
        for (long i = 0; i < k; ++i) sum -= T[i * nz + eidx[k]] * w[i];
        w[k] = sum / T[k * nz + eidx[k]];
    }
    for (long j = 0; j < nz; ++j) {
        double sum = gk[j];
        for (long i = 0; i < L; ++i) sum += T[i * nz + j] * w[i];
        gt[j] = sum;
    }
    return L;
}

/* A frame the method can take: finite h ≥ 0, g, A and b; bounds not NaN, lo ≤ hi. */
static int well_formed(long nz, long nr, const double *hk, const double *gk, const double *Ak,
                       const double *bk, const double *lk, const double *uk)
{
    for (long j = 0; j < nz; ++j)
        if (!(isfinite(hk[j]) && hk[j] >= 0.0 && isfinite(gk[j]) && lk[j] <= uk[j]))
            return 0;
    for (long i = 0; i < nr; ++i) {
        if (!isfinite(bk[i])) return 0;
        for (long j = 0; j < nz; ++j) if (!isfinite(Ak[i * nz + j])) return 0;
    }
    return 1;
}

/* Returns 0, or -1 when the workspace cannot be allocated. ok[k] = 1 for a certified frame,
 * iters[k] its iterations; start (K × nz, may be NULL): initial sets, 0 free, 1 lower, 2 upper. */
int symbio_qp_active_set(long K, long nz, long nr, const double *h, const double *g,
                         const double *A, const double *b, const double *lo, const double *hi,
                         double tol, long max_iter, const signed char *start, double *z,
                         signed char *ok, long *iters)
{
    const long nmax = nr + nz;
    const size_t nzs = (size_t)(nz > 0 ? nz : 1), nrs = (size_t)(nr > 0 ? nr : 1);
    signed char *state = malloc(nzs);
    long *zidx = malloc(sizeof(long) * nzs);
    long *eidx = malloc(sizeof(long) * nzs);
    double *M = malloc(sizeof(double) * (size_t)(nmax * nmax > 0 ? nmax * nmax : 1));
    double *r = malloc(sizeof(double) * (size_t)(nmax > 0 ? nmax : 1));
    double *grad = malloc(sizeof(double) * nzs);
    double *T = malloc(sizeof(double) * nrs * nzs);
    double *qb = malloc(sizeof(double) * nrs);
    double *gt = malloc(sizeof(double) * nzs);
    double *w = malloc(sizeof(double) * nrs);
    if (!state || !zidx || !eidx || !M || !r || !grad || !T || !qb || !gt || !w) {
        free(state); free(zidx); free(eidx); free(M); free(r); free(grad);
        free(T); free(qb); free(gt); free(w);
        return -1;
    }
    const double btol = tol > 1e-12 ? tol : 1e-12;
    for (long k = 0; k < K; ++k) {
        const double *hk = h + k * nz, *gk = g + k * nz, *Ak = A + k * nr * nz;
        const double *bk = b + k * nr, *lk = lo + k * nz, *uk = hi + k * nz;
        double *zk = z + k * nz;
        ok[k] = 0;
        iters[k] = 0;
        if (!well_formed(nz, nr, hk, gk, Ak, bk, lk, uk)) {  /* not solved: the caller says */
            for (long j = 0; j < nz; ++j) zk[j] = NAN;
            continue;
        }
        for (long j = 0; j < nz; ++j) {
            signed char s = start ? start[k * nz + j] : FREE;
            if (s == AT_LO && !isfinite(lk[j])) s = FREE;
            if (s == AT_HI && !isfinite(uk[j])) s = FREE;
            state[j] = s;
        }
        const long L = eliminate(nz, nr, hk, gk, Ak, bk, lk, uk, eidx, T, qb, gt, w);
        if (L > 0) {
            for (long e = 0; e < L; ++e) state[eidx[e]] = ELIM;
            ok[k] = (signed char)hik(nz, nr - L, nz, hk, gt, T + L * nz, qb + L, lk, uk, btol,
                                     max_iter, state, zk, &iters[k], zidx, M, r, grad);
            /* R z_E = (Qᵀ b)[:L] − (Qᵀ A)[:L, others] z (back substitution) */
            for (long e = L - 1; e >= 0; --e) {
                double sum = qb[e];
                for (long j = 0; j < nz; ++j)
                    if (state[j] != ELIM) sum -= T[e * nz + j] * zk[j];
                for (long f = e + 1; f < L; ++f) sum -= T[e * nz + eidx[f]] * zk[eidx[f]];
                zk[eidx[e]] = sum / T[e * nz + eidx[e]];
            }
        } else {
            ok[k] = (signed char)hik(nz, nr, nz, hk, gk, Ak, bk, lk, uk, btol, max_iter, state,
                                     zk, &iters[k], zidx, M, r, grad);
        }
        for (long j = 0; j < nz; ++j) {  /* onto the box (NaN stays NaN) */
            if (zk[j] < lk[j]) zk[j] = lk[j];
            if (zk[j] > uk[j]) zk[j] = uk[j];
        }
    }
    free(state); free(zidx); free(eidx); free(M); free(r); free(grad);
    free(T); free(qb); free(gt); free(w);
    return 0;
}
