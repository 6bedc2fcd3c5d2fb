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

enum { FREE = 0, AT_LO = 1, AT_HI = 2 };

/* from this iteration on, one index changes per iteration */
#define SINGLE_FROM 8

/* M x = r, M n×n row-major (overwritten), r overwritten by x. 0 when singular. */
static int solve_dense(long n, double *M, double *r)
{
    double scale = 0.0;
    for (long i = 0; i < n * n; ++i) {
        double v = fabs(M[i]);
        if (v > scale) scale = v;
    }
    if (!(scale > 0.0)) return n == 0;
    const double tiny = 1e-13 * scale;
    for (long k = 0; k < n; ++k) {
        long p = k;
        double best = fabs(M[k * n + k]);
        for (long i = k + 1; i < n; ++i) {
            double v = fabs(M[i * n + k]);
            if (v > best) { best = v; p = i; }
        }
        if (!(best > tiny)) return 0;
        if (p != k) {
            for (long j = k; j < n; ++j) {
                double t = M[k * n + j]; M[k * n + j] = M[p * n + j]; M[p * n + j] = t;
            }
            double t = r[k]; r[k] = r[p]; r[p] = t;
        }
        const double inv = 1.0 / M[k * n + k];
        for (long i = k + 1; i < n; ++i) {
            const double f = M[i * n + k] * inv;
            if (f == 0.0) continue;
            for (long j = k + 1; j < n; ++j) M[i * n + j] -= f * M[k * n + j];
            r[i] -= f * r[k];
        }
    }
    for (long k = n - 1; k >= 0; --k) {
        double s = r[k];
        for (long j = k + 1; j < n; ++j) s -= M[k * n + j] * r[j];
        r[k] = s / M[k * n + k];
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
    signed char *state = malloc((size_t)nz);
    long *zidx = malloc(sizeof(long) * (size_t)(nz > 0 ? nz : 1));
    double *M = malloc(sizeof(double) * (size_t)(nmax * nmax > 0 ? nmax * nmax : 1));
    double *r = malloc(sizeof(double) * (size_t)(nmax > 0 ? nmax : 1));
    double *grad = malloc(sizeof(double) * (size_t)(nz > 0 ? nz : 1));
    if (!state || !zidx || !M || !r || !grad) {
        free(state); free(zidx); free(M); free(r); free(grad);
        return -1;
    }
    const double btol = tol > 1e-12 ? tol : 1e-12;
    for (long k = 0; k < K; ++k) {
        const double *hk = h + k * nz, *gk = g + k * nz, *Ak = A + k * nr * nz;
        const double *bk = b + k * nr, *lk = lo + k * nz, *uk = hi + k * nz;
        double *zk = z + k * nz;
        ok[k] = 0;
        iters[k] = 0;
        for (long j = 0; j < nz; ++j) {
            signed char s = start ? start[k * nz + j] : FREE;
            if (s == AT_LO && !isfinite(lk[j])) s = FREE;
            if (s == AT_HI && !isfinite(uk[j])) s = FREE;
            state[j] = s;
        }
        for (long it = 1; it <= max_iter; ++it) {
            iters[k] = it;
            long nZ = 0;
            for (long j = 0; j < nz; ++j)
                if (state[j] == FREE && !(hk[j] > 0.0)) zidx[nZ++] = j;
            const long n = nr + nZ;
            memset(M, 0, sizeof(double) * (size_t)(n * n));
            for (long i = 0; i < nr; ++i) r[i] = bk[i];
            for (long j = 0; j < nz; ++j) {
                if (state[j] != FREE) {
                    const double zx = state[j] == AT_LO ? lk[j] : uk[j];
                    for (long i = 0; i < nr; ++i) r[i] -= Ak[i * nz + j] * zx;
                } else if (hk[j] > 0.0) {
                    const double w = 1.0 / hk[j], gw = gk[j] * w;
                    for (long i = 0; i < nr; ++i) {
                        const double aw = Ak[i * nz + j] * w;
                        if (aw == 0.0) continue;
                        r[i] += Ak[i * nz + j] * gw;
                        for (long c = 0; c <= i; ++c) M[i * n + c] -= aw * Ak[c * nz + j];
                    }
                }
            }
            for (long i = 0; i < nr; ++i)
                for (long c = 0; c < i; ++c) M[c * n + i] = M[i * n + c];
            for (long t = 0; t < nZ; ++t) {
                const long j = zidx[t];
                for (long i = 0; i < nr; ++i) {
                    M[i * n + nr + t] = Ak[i * nz + j];
                    M[(nr + t) * n + i] = Ak[i * nz + j];
                }
                r[nr + t] = -gk[j];
            }
            if (!solve_dense(n, M, r)) {  /* singular: left to the caller */
                for (long j = 0; j < nz; ++j) zk[j] = NAN;
                break;
            }
            /* z and the multipliers grad = h z + g + Aᵀν */
            double gscale = 1.0;
            int finite = 1;
            long t = 0;
            for (long j = 0; j < nz; ++j) {
                double at = 0.0;
                for (long i = 0; i < nr; ++i) at += Ak[i * nz + j] * r[i];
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
                if (state[j] == FREE) good = zk[j] >= lk[j] - btol && zk[j] <= uk[j] + btol;
                else if (state[j] == AT_LO) good = grad[j] >= -btol * gscale;
                else good = grad[j] <= btol * gscale;
            }
            if (good) { ok[k] = 1; break; }
            if (!finite) break;
            /* the update: every violated index at once (the primal–dual active-set step);
             * after SINGLE_FROM iterations only the most violated one, which breaks the
             * cycles the simultaneous step can enter on problems that are not M-matrices */
            int changed = 0;
            long worst = -1;
            double worst_v = 0.0;
            signed char worst_s = FREE;
            for (long j = 0; j < nz; ++j) {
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
            if (!changed) break;
        }
        for (long j = 0; j < nz; ++j) {  /* onto the box (NaN stays NaN) */
            if (zk[j] < lk[j]) zk[j] = lk[j];
            if (zk[j] > uk[j]) zk[j] = uk[j];
        }
    }
    free(state); free(zidx); free(M); free(r); free(grad);
    return 0;
}
