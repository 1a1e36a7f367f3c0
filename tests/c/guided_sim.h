/* A point mass guided by a simulated human (paper 2, eqs. 1-2) in a disturbance field, for the tests of
 * the guided laws: M x'' + B x' = f_h + d + u, f_h = M x_h'' + B x_h' - K_h (x - x_h) - K_hv (x' - x_h'),
 * integrated at 0.1 ms with the law's command held over each 1 ms control step. */
#ifndef VI_GUIDED_SIM_H
#define VI_GUIDED_SIM_H

#include "laws/guided_laws.h"

typedef enum { LAW_OFF, LAW_VELOCITY, LAW_ADAPTIVE, LAW_ILC } sim_law;

typedef struct sim_field {
    int paper2_repetitive; /* 1: paper 2's repetitive field, d_x = 28 sin^2(160 x) x + 4 sin^2(80 x) x',
                              d_y = 28 cos^2(240 y) y + 4 cos^2(40 y) y' (Section V); the rest is ignored */
    double k_N_m, b_Ns_m;  /* d = k x + b x' (paper 2's virtual field) */
    double periodic_N;     /* plus a spatially periodic force along y: periodic_N sin(2 pi x / wavelength) */
    double wavelength_m;
} sim_field;

typedef struct sim_result {
    double rms_error_m;                       /* RMS |x - x_h| over the run (or over the last iteration) */
    double rms_d_err_rel;                     /* RMS |d^ - d| / RMS |d| over the second half of the run */
    double rms_first_iter_m, rms_last_iter_m; /* repetitive: RMS |x - x_h| of the first and last iteration */
    double d_err_first_iter, d_err_last_iter; /* repetitive: RMS |d^ - d| / RMS |d| per iteration */
} sim_result;

/* Circle of radius R [m], period T [s] for duration_s (non-repetitive); or, with iterations > 0, one
 * path per iteration with the given per-iteration durations (repetitive): an arc back and forth along x,
 * or with circle_iterations one circle per iteration (paper 2's repetitive task). */
typedef struct sim_task {
    double radius_m, period_s, duration_s;
    int iterations, circle_iterations;
    double iteration_s[16];
} sim_task;

sim_result sim_run(sim_law law, const sim_task *task, const sim_field *field, const vi_adaptive_params *ap,
                   const vi_ilc_params *ip, const vi_velocity_law_params *vp);

#endif
