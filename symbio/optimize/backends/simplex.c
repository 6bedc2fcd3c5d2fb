/* symbio: the per-frame LPs of static optimization (p = 1, min–max) by a bounded-variable
 * primal simplex method, dense, in C, batched over frames.
 *
 * Every frame k is   min gᵀx   s.t.  A x = b,  lo ≤ x ≤ hi   (A: m × n, row-major; bounds
 * may be ±inf). Phase 1 adds one artificial variable per row (its column ±e_i, so that the
 * start is feasible with every structural variable at a finite bound, or at 0 when free)
 * — except where a structural column is a multiple of e_i (a slack, a reserve) and can take
 * up the row's residual within its bounds: it starts basic there (a crash basis) — and
 * minimises their sum; phase 2 fixes them at 0 and minimises gᵀx. The entering variable
 * is the one of largest reduced cost (Dantzig), and after DEGENERATE_RUN pivots in a row
 * that do not move, the first eligible one (Bland's rule, which cannot cycle); ties of the
 * ratio test go to the smallest index.
 *
 * The tableau accumulates rounding, so the result is certified from the original data: the
 * basic variables are solved again from B x_B = b − N x_N (Gaussian elimination with partial
 * pivoting), the duals from Bᵀ y = g_B, and the frame is accepted (status 1) when every
 * variable keeps its bounds and every non-basic reduced cost g_j − a_jᵀy has the sign of
 * its bound (within tol, relative) — the LP's optimality conditions. Otherwise status 0
 * (iteration limit, numerical trouble), 2 (infeasible: phase 1 ends above tol) or 3
 * (unbounded); the caller solves such frames by other means.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dense.h"

enum { BASIC = 0, AT_LO = 1, AT_HI = 2, AT_ZERO = 3 };

#define DEGENERATE_RUN 8
#define PIVOT_TOL 1e-9

typedef struct {
    long n, m, N;            /* structural, rows, structural + artificial */
    double *T;               /* m × N tableau B⁻¹[A | S] */
    double *x, *lo, *hi, *c, *d;
    signed char *state;
    long *basis;             /* basis[i]: the variable basic in row i */
} LP;

static void reduced_costs(LP *lp)
{
    for (long j = 0; j < lp->N; ++j) {
        double s = lp->c[j];
        for (long i = 0; i < lp->m; ++i) s -= lp->c[lp->basis[i]] * lp->T[i * lp->N + j];
        lp->d[j] = lp->state[j] == BASIC ? 0.0 : s;
    }
}

/* One phase; returns 1 optimal, 3 unbounded, 0 iteration limit. */
static int phase(LP *lp, double tol, long max_iter, long *iters)
{
    const long m = lp->m, N = lp->N;
    long degenerate = 0;
    reduced_costs(lp);
    for (;;) {
        if (*iters >= max_iter) return 0;
        /* entering variable and its direction */
        long enter = -1;
        int dir = 0;
        double best = 0.0;
        const int bland = degenerate >= DEGENERATE_RUN;
        for (long j = 0; j < N; ++j) {
            const signed char s = lp->state[j];
            if (s == BASIC || lp->lo[j] == lp->hi[j]) continue;
            const double dj = lp->d[j];
            int dj_dir = 0;
            if ((s == AT_LO || s == AT_ZERO) && dj < -tol) dj_dir = 1;
            else if ((s == AT_HI || s == AT_ZERO) && dj > tol) dj_dir = -1;
            if (!dj_dir) continue;
            if (bland) { enter = j; dir = dj_dir; break; }
            if (fabs(dj) > best) { best = fabs(dj); enter = j; dir = dj_dir; }
        }
        if (enter < 0) return 1;
        ++*iters;
        /* ratio test: the entering variable moves by t·dir, basic i by −t·dir·T_i,enter */
        double t = INFINITY;
        long leave = -1;
        int leave_state = AT_LO;
        if (isfinite(lp->lo[enter]) && isfinite(lp->hi[enter])) t = lp->hi[enter] - lp->lo[enter];
        for (long i = 0; i < m; ++i) {
            const double a = lp->T[i * N + enter];
            if (fabs(a) <= PIVOT_TOL) continue;
            const double delta = -dir * a;
            const long b = lp->basis[i];
            double lim = INFINITY;
            int st = AT_LO;
            if (delta < 0.0 && isfinite(lp->lo[b])) { lim = (lp->x[b] - lp->lo[b]) / -delta; st = AT_LO; }
            else if (delta > 0.0 && isfinite(lp->hi[b])) { lim = (lp->hi[b] - lp->x[b]) / delta; st = AT_HI; }
            if (lim < 0.0) lim = 0.0;
            if (lim < t || (lim == t && leave >= 0 && b < lp->basis[leave])) {
                t = lim; leave = i; leave_state = st;
            }
        }
        if (!isfinite(t)) return 3;
        degenerate = t == 0.0 ? degenerate + 1 : 0;
        /* move */
        lp->x[enter] += dir * t;
        for (long i = 0; i < m; ++i) lp->x[lp->basis[i]] -= dir * t * lp->T[i * N + enter];
        if (leave < 0) {  /* the entering variable reaches its other bound */
            lp->state[enter] = dir > 0 ? AT_HI : AT_LO;
            lp->x[enter] = dir > 0 ? lp->hi[enter] : lp->lo[enter];
            continue;
        }
        const long out = lp->basis[leave];
        lp->state[out] = (signed char)leave_state;
        lp->x[out] = leave_state == AT_LO ? lp->lo[out] : lp->hi[out];
        lp->state[enter] = BASIC;
        lp->basis[leave] = enter;
        /* pivot on T[leave, enter] */
        double *row = lp->T + leave * N;
        const double inv = 1.0 / row[enter];
        for (long j = 0; j < N; ++j) row[j] *= inv;
        for (long i = 0; i < m; ++i) {
            if (i == leave) continue;
            double *ri = lp->T + i * N;
            const double f = ri[enter];
            if (f == 0.0) continue;
            for (long j = 0; j < N; ++j) ri[j] -= f * row[j];
        }
        const double fd = lp->d[enter];
        for (long j = 0; j < N; ++j) lp->d[j] -= fd * row[j];
        lp->d[enter] = 0.0;
    }
}

/* The certificate from the original data (see the file's comment): 1 or 0. */
static int certify(LP *lp, const double *A, const double *b, const double *sgn, double tol,
                   double rscale, double *M, double *r)
{
    const long m = lp->m, n = lp->n, N = lp->N;
#define COL(i, j) ((j) < n ? A[(i) * n + (j)] : ((j) - n == (i) ? sgn[i] : 0.0))
    for (long i = 0; i < m; ++i) {
        double s = b[i];
        for (long j = 0; j < N; ++j)
            if (lp->state[j] != BASIC) s -= COL(i, j) * lp->x[j];
        r[i] = s;
        for (long k = 0; k < m; ++k) M[i * m + k] = COL(i, lp->basis[k]);
    }
    if (!solve_dense(m, M, r)) return 0;
    double scale = 1.0;
    for (long j = 0; j < N; ++j) if (isfinite(lp->x[j]) && fabs(lp->x[j]) > scale) scale = fabs(lp->x[j]);
    for (long k = 0; k < m; ++k) {
        const long j = lp->basis[k];
        /* an artificial left in the basis is a residual of its row: relative to the rows */
        const double slack = j >= n ? tol * rscale : tol * scale;
        if (!(r[k] >= lp->lo[j] - slack && r[k] <= lp->hi[j] + slack)) return 0;
        lp->x[j] = r[k] < lp->lo[j] ? lp->lo[j] : (r[k] > lp->hi[j] ? lp->hi[j] : r[k]);
    }
    /* duals: Bᵀ y = c_B */
    for (long k = 0; k < m; ++k) {
        r[k] = lp->c[lp->basis[k]];
        for (long i = 0; i < m; ++i) M[k * m + i] = COL(i, lp->basis[k]);
    }
    if (!solve_dense(m, M, r)) return 0;
    double cscale = 1.0;
    for (long j = 0; j < N; ++j) if (fabs(lp->c[j]) > cscale) cscale = fabs(lp->c[j]);
    for (long j = 0; j < N; ++j) {
        const signed char s = lp->state[j];
        if (s == BASIC || lp->lo[j] == lp->hi[j]) continue;
        double dj = lp->c[j];
        for (long i = 0; i < m; ++i) dj -= COL(i, j) * r[i];
        if ((s == AT_LO || s == AT_ZERO) && dj < -tol * cscale) return 0;
        if ((s == AT_HI || s == AT_ZERO) && dj > tol * cscale) return 0;
    }
#undef COL
    return 1;
}

/* Returns 0, or -1 when the workspace cannot be allocated. status[k]: 1 optimal (certified),
 * 0 not solved, 2 infeasible, 3 unbounded; iters[k]: simplex pivots of both phases. */
int symbio_lp_simplex(long K, long n, long m, const double *g, const double *A,
                      const double *b, const double *lo, const double *hi, double tol,
                      long max_iter, double *x, signed char *status, long *iters)
{
    const long N = n + m;
    LP lp;
    lp.n = n; lp.m = m; lp.N = N;
    lp.T = malloc(sizeof(double) * (size_t)(m * N > 0 ? m * N : 1));
    const size_t Ns = (size_t)(N > 0 ? N : 1);
    lp.x = malloc(sizeof(double) * Ns);
    lp.lo = malloc(sizeof(double) * Ns);
    lp.hi = malloc(sizeof(double) * Ns);
    lp.c = malloc(sizeof(double) * Ns);
    lp.d = malloc(sizeof(double) * Ns);
    lp.state = malloc(Ns);
    lp.basis = malloc(sizeof(long) * (size_t)(m > 0 ? m : 1));
    double *sgn = malloc(sizeof(double) * (size_t)(m > 0 ? m : 1));
    double *M = malloc(sizeof(double) * (size_t)(m * m > 0 ? m * m : 1));
    double *r = malloc(sizeof(double) * (size_t)(m > 0 ? m : 1));
    if (!lp.T || !lp.x || !lp.lo || !lp.hi || !lp.c || !lp.d || !lp.state || !lp.basis || !sgn
        || !M || !r) {
        free(lp.T); free(lp.x); free(lp.lo); free(lp.hi); free(lp.c); free(lp.d);
        free(lp.state); free(lp.basis); free(sgn); free(M); free(r);
        return -1;
    }
    const double ftol = tol > 1e-12 ? tol : 1e-12;
    for (long k = 0; k < K; ++k) {
        const double *gk = g + k * n, *Ak = A + k * m * n, *bk = b + k * m;
        const double *lk = lo + k * n, *uk = hi + k * n;
        status[k] = 0;
        iters[k] = 0;
        int formed = 1;  /* finite g, A and b; bounds not NaN, lo ≤ hi */
        double ascale = 0.0, bscale = 0.0;
        for (long j = 0; j < n; ++j)
            if (!(isfinite(gk[j]) && lk[j] <= uk[j])) formed = 0;
        for (long i = 0; i < m; ++i) {
            if (!isfinite(bk[i])) formed = 0;
            if (fabs(bk[i]) > bscale) bscale = fabs(bk[i]);
            for (long j = 0; j < n; ++j) {
                if (!isfinite(Ak[i * n + j])) formed = 0;
                if (fabs(Ak[i * n + j]) > ascale) ascale = fabs(Ak[i * n + j]);
            }
        }
        if (!formed) {
            for (long j = 0; j < n; ++j) x[k * n + j] = NAN;
            continue;
        }
        /* the rows' scale, for the feasibility tolerances (relative: no floor of 1) */
        const double rscale = (bscale > ascale ? bscale : ascale) > 0.0
                                  ? (bscale > ascale ? bscale : ascale) : 1.0;
        /* the start: structural variables at a finite bound (or 0), artificials take up
         * the residual */
        for (long j = 0; j < n; ++j) {
            lp.lo[j] = lk[j]; lp.hi[j] = uk[j];
            if (isfinite(lk[j])) { lp.x[j] = lk[j]; lp.state[j] = AT_LO; }
            else if (isfinite(uk[j])) { lp.x[j] = uk[j]; lp.state[j] = AT_HI; }
            else { lp.x[j] = 0.0; lp.state[j] = AT_ZERO; }
            lp.c[j] = 0.0;
        }
        for (long i = 0; i < m; ++i) {
            double res = bk[i];
            for (long j = 0; j < n; ++j) res -= Ak[i * n + j] * lp.x[j];
            const long a = n + i;
            lp.lo[a] = 0.0; lp.hi[a] = INFINITY; lp.c[a] = 1.0;
            double *row = lp.T + i * N;
            /* a crash basis: a column that is a multiple of e_i (a slack, a reserve) takes
             * up the row's residual where its bounds allow, else the row's artificial */
            long crash = -1;
            for (long j = 0; j < n && crash < 0; ++j) {
                const double aij = Ak[i * n + j];
                if (aij == 0.0 || lp.state[j] == BASIC) continue;
                int unit = 1;
                for (long q = 0; q < m && unit; ++q) if (q != i && Ak[q * n + j] != 0.0) unit = 0;
                if (!unit) continue;
                const double xj = lp.x[j] + res / aij;
                if (xj >= lk[j] && xj <= uk[j]) crash = j;
            }
            if (crash >= 0) {
                const double aij = Ak[i * n + crash];
                sgn[i] = 1.0;
                lp.x[crash] += res / aij;
                lp.state[crash] = BASIC; lp.basis[i] = crash;
                lp.x[a] = 0.0; lp.state[a] = AT_LO;
                for (long j = 0; j < n; ++j) row[j] = Ak[i * n + j] / aij;
                for (long j = n; j < N; ++j) row[j] = j - n == i ? 1.0 / aij : 0.0;
            } else {
                sgn[i] = res >= 0.0 ? 1.0 : -1.0;
                lp.x[a] = fabs(res); lp.state[a] = BASIC; lp.basis[i] = a;
                for (long j = 0; j < n; ++j) row[j] = sgn[i] * Ak[i * n + j];
                for (long j = n; j < N; ++j) row[j] = j - n == i ? 1.0 : 0.0;
            }
        }
        int st = phase(&lp, ftol, max_iter, &iters[k]);
        if (st != 1) goto out;  /* phase 1 is bounded below: the iteration limit */
        double infeas = 0.0;
        for (long i = 0; i < m; ++i) infeas += lp.x[n + i];
        if (infeas > ftol * rscale * (double)(m > 0 ? m : 1)) { status[k] = 2; goto out; }
        /* phase 2: artificials fixed at 0 */
        for (long i = 0; i < m; ++i) {
            const long a = n + i;
            lp.hi[a] = 0.0; lp.c[a] = 0.0;
            if (lp.state[a] != BASIC) { lp.state[a] = AT_LO; lp.x[a] = 0.0; }
        }
        for (long j = 0; j < n; ++j) lp.c[j] = gk[j];
        st = phase(&lp, ftol, max_iter, &iters[k]);
        if (st == 3) { status[k] = 3; goto out; }
        if (st != 1) goto out;
        status[k] = (signed char)certify(&lp, Ak, bk, sgn, ftol, rscale, M, r);
    out:
        for (long j = 0; j < n; ++j) x[k * n + j] = lp.x[j];
    }
    free(lp.T); free(lp.x); free(lp.lo); free(lp.hi); free(lp.c); free(lp.d);
    free(lp.state); free(lp.basis); free(sgn); free(M); free(r);
    return 0;
}
