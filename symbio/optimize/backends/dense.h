/* symbio: dense linear solves shared by the per-frame solvers (active_set.c, simplex.c);
 * included by both, and part of their libraries' digests (symbio/optimize/backends/
 * _native.py). */
#ifndef SYMBIO_DENSE_H
#define SYMBIO_DENSE_H

#include <math.h>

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

#endif
