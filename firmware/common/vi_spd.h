/* Cholesky factor and solves of small symmetric positive definite matrices (n <= 12, row-major), in
 * plain loops: no allocation, and no library kernel that keeps a heap fallback (Eigen's blocked LLT and
 * triangular solvers do, for sizes beyond its stack limit, which the heap-free microcontroller link
 * refuses even though those sizes never occur here). */
#ifndef VI_SPD_H
#define VI_SPD_H

#include <math.h>

/* L (lower, zeros above) with L L^T = A. 1, or 0 when A is not positive definite (a pivot <= 0 or NaN). */
static inline int vi_chol(const double *A, int n, double *L)
{
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j <= i; ++j) {
            double s = A[i * n + j];
            for (int k = 0; k < j; ++k) s -= L[i * n + k] * L[j * n + k];
            if (i == j) {
                if (!(s > 0.0)) return 0;
                L[i * n + i] = sqrt(s);
            } else {
                L[i * n + j] = s / L[j * n + j];
            }
        }
        for (int j = i + 1; j < n; ++j) L[i * n + j] = 0.0;
    }
    return 1;
}

/* x <- A^-1 x for A = L L^T: forward, then backward substitution. */
static inline void vi_chol_solve(const double *L, int n, double *x)
{
    for (int i = 0; i < n; ++i) {
        double s = x[i];
        for (int k = 0; k < i; ++k) s -= L[i * n + k] * x[k];
        x[i] = s / L[i * n + i];
    }
    for (int i = n - 1; i >= 0; --i) {
        double s = x[i];
        for (int k = i + 1; k < n; ++k) s -= L[k * n + i] * x[k];
        x[i] = s / L[i * n + i];
    }
}

/* A^-1 (row-major n x n) from L, one column per solve. */
static inline void vi_chol_inverse(const double *L, int n, double *A_inv)
{
    for (int c = 0; c < n; ++c) {
        double x[12];
        for (int i = 0; i < n; ++i) x[i] = i == c ? 1.0 : 0.0;
        vi_chol_solve(L, n, x);
        for (int i = 0; i < n; ++i) A_inv[i * n + c] = x[i];
    }
}

#endif
