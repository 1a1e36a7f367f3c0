/* LQR impedance gains of paper 1 (eqs. 14-18, 28): the double integrator per Cartesian direction,
 * discretised exactly (zero-order hold) at dt: A = [1 dt; 0 1], B = [dt^2/2; dt], cost q e^2 + r u^2.
 *
 * With A, B block-diagonal copies of that integrator and R = r I, an SPD Q = V diag(l) V^T decouples in
 * V's frame into scalar problems whose gains depend on l/r alone (field-notes.md). So one table of the
 * scalar DARE solutions k(s), d(s) over log s, s = q/r, gives the full gains
 *     K = V diag(k(l_i / r)) V^T,  D = V diag(d(l_i / r)) V^T      (unit mass: k in 1/s^2, d in 1/s)
 * exact up to interpolation, for any SPD Q in the table's range. The table is solved once at init (the
 * structured doubling algorithm) and every entry's Riccati residual is checked there.
 * Units: with the double integrator of unit mass, K [N/m per kg] and D [Ns/m per kg]; paper 1 uses them
 * as the Cartesian stiffness [N/m] and damping [Ns/m]. No allocation anywhere. */
#ifndef VI_LQR_GAINS_H
#define VI_LQR_GAINS_H

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_LQR_TABLE_MAX_POINTS = 2048 };

typedef struct vi_lqr_table {
    double dt_s;                           /* sample time the table was solved for [s] */
    double log_s_min;                      /* natural log of the smallest s = q/r in the table */
    double log_s_step;                     /* spacing in log s */
    int n;                                 /* points used, 2..VI_LQR_TABLE_MAX_POINTS */
    double max_rel_residual;               /* largest relative Riccati residual over the table (checked at init) */
    double log_k[VI_LQR_TABLE_MAX_POINTS]; /* log of the stiffness gain k(s) */
    double log_d[VI_LQR_TABLE_MAX_POINTS]; /* log of the damping gain d(s) */
} vi_lqr_table;

/* Exact scalar DARE gains [k, d] = (r + B'PB)^-1 B'PA for cost weight ratio s = q/r, and the relative
 * Riccati residual of P. VI_OK, VI_E_ARG (dt or s not positive and finite), VI_E_RANGE (no convergence). */
int vi_lqr_scalar_dare(double dt_s, double s, double *k, double *d, double *rel_residual);

/* Solves the table for dt over s in [s_min, s_max] with n points (log-spaced). VI_OK, VI_E_ARG, or
 * VI_E_RANGE if any entry fails to converge or leaves a relative residual above 1e-9. */
int vi_lqr_table_init(vi_lqr_table *t, double dt_s, double s_min, double s_max, int n);

/* Interpolated scalar gains (linear in log-log). s outside the table is clamped to its ends and
 * VI_E_RANGE returned with the clamped gains; VI_E_NONFINITE for NaN. */
int vi_lqr_table_gains(const vi_lqr_table *t, double s, double *k, double *d);

/* Full translational gains for a 3x3 SPD Q (row-major) and r > 0: K, D 3x3 row-major, symmetric.
 * VI_OK; VI_E_NONFINITE; VI_E_RANGE if Q is not SPD (K = D = 0 then) or an eigenvalue lies outside the
 * table (gains clamped as in vi_lqr_table_gains). */
int vi_lqr_gains(const vi_lqr_table *t, const double Q[9], double r, double K[9], double D[9]);

/* Paper 1, Case 2: K = scale * Q and D = 2 zeta K^(1/2) (matrix square root, unit mass), so every
 * eigen-direction has damping ratio zeta. VI_OK, VI_E_NONFINITE, VI_E_RANGE (Q not SPD or scale <= 0). */
int vi_impedance_scaled(const double Q[9], double scale, double zeta, double K[9], double D[9]);

#ifdef __cplusplus
}
#endif
#endif
