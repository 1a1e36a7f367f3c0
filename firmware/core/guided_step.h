/* The controller's step in hold and guided modes, then the output chain.
 *
 * Hold: a constant Cartesian impedance (eq. 25, fixed K and D, nullspace posture term) about the pose at
 * entry. Guided (paper 2): the reference x_r is the admittance of the measured human force (eq. 5,
 * M x_r'' + B x_r' = f_h) and the law's force u is added on the TCP:
 *   base "admittance":  F = K (x_r - x) + D (x_r' - x') + u   (the robot renders M, B; off: u = 0)
 *   base "transparent": F = -D_t x' + u                        (the human moves the arm itself, as in paper 2's
 *                                                               "control off"; x_r only defines e = x - x_r)
 * with u from the law: off (0), velocity-based (eq. 24), adaptive (eqs. 11-12) or iterative (eqs. 20-21),
 * all in task coordinates x = p - p_start, along the axes law_axis selects (another axis gives the law zero
 * x, x', e': nothing learned, no force; paper 2's tasks are planar, n = 2). The orientation is held by the rotational
 * block either way. Iterations (paper 2, Section V-B): one ends when the TCP speed stays below iteration_speed for
 * iteration_still_s; the next begins when it moves again (the ILC's t = 0). A movement shorter than
 * iteration_min_s before such a still spell is no iteration (the arm twitching under the field before the human
 * starts): it is not counted and the ILC takes back what it learned in it.
 * A pure function of (state, params, input); the ILC profile is allocated at init, nothing after. */
#ifndef VI_GUIDED_STEP_H
#define VI_GUIDED_STEP_H

#include <stdint.h>

#include "laws/cartesian_impedance.h"
#include "laws/guided_laws.h"
#include "laws/output_chain.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { VI_LAW_OFF = 0, VI_LAW_VELOCITY = 1, VI_LAW_ADAPTIVE = 2, VI_LAW_ILC = 3 } vi_guided_law;
typedef enum { VI_BASE_ADMITTANCE = 0, VI_BASE_TRANSPARENT = 1 } vi_guided_base;
/* eq. 5's M: the constant admittance.M_kg, or the arm's own translational inertia at the TCP this step (the
 * 3x3 block of Lambda(q) = (J M(q)^-1 J^T)^-1 with the orientation held): paper 2's M is the robot's inertia,
 * "time-varying and state-related". With the arm's, e' = x' - x_r' carries no inertia mismatch for the laws
 * to learn as disturbance (on the Panda the mismatch against a constant 3 kg reaches 8 kg along x). */
typedef enum { VI_INERTIA_CONSTANT = 0, VI_INERTIA_ARM = 1 } vi_guided_inertia;

typedef struct vi_guided_params {
    vi_admittance_params admittance;
    double K[36], D[36];       /* impedance about the reference, 6x6 row-major (translation: admittance base) */
    double D_transparent_Ns_m; /* transparent base: translational damping */
    vi_guided_base base;
    vi_guided_inertia inertia;
    vi_guided_law law;
    int law_axis[3]; /* 1: the law acts along O's x, y, z; 0: not (paper 2's n = 2: x, y) */
    vi_velocity_law_params velocity;
    vi_adaptive_params adaptive;
    vi_ilc_params ilc;
    double iteration_speed_m_s, iteration_still_s, iteration_min_s;
    double wrench_bound_N; /* |f_h| above it: the force is not followed, a fault bit is set */
    vi_impedance_params impedance;
    vi_output_chain_params chain;
} vi_guided_params;

typedef struct vi_guided_state {
    vi_admittance_state admittance;
    double O_p_r_m[3], O_v_r_m_s[3]; /* the reference */
    double O_R_r[9];
    double O_M_kg[9];       /* eq. 5's M used last step (the arm's: kept through a singular q) */
    double O_p_start_m[3];  /* task origin of the laws */
    vi_guided_gains gains;  /* adaptive law */
    vi_ilc_state ilc;       /* iterative law (profile allocated at init) */
    int moving;             /* iteration detection */
    size_t still_steps;     /* consecutive steps below iteration_speed_m_s */
    size_t iteration_steps; /* steps since the current iteration began */
    unsigned iteration;     /* iterations begun */
    vi_output_chain_state chain;
} vi_guided_state;

typedef struct vi_guided_step_input {
    double q_rad[7], dq_rad_s[7];
    double O_f_h_N[3]; /* measured human force at the TCP (FtWrench) */
    int follow;        /* 1: guided, 0: hold */
    uint32_t faults_in;
} vi_guided_step_input;

typedef struct vi_guided_step_output {
    double tau_Nm[7];
    vi_impedance_output impedance;
    double K[36], D[36];           /* impedance applied this step (the transparent base: no spring) */
    double O_u_N[3], O_d_hat_N[3]; /* the law's force and learned disturbance */
    unsigned iteration;
    uint32_t faults; /* latched chain faults (vi_fault) */
    uint32_t status; /* this step's vi_status bits (WRENCH_BOUND) */
} vi_guided_step_output;

/* Reference at the TCP pose of q, at rest; the ILC (law VI_LAW_ILC) works in ilc_mem (see vi_ilc_init_in;
 * NULL for the other laws). VI_E_ARG on bad parameters (or the arm's inertia asked for at a singular q),
 * VI_E_RANGE when ilc_mem is too small. */
int vi_guided_init_in(vi_guided_state *s, const vi_guided_params *p, const double q_rad[7],
                      const vi_ilc_storage *ilc_mem);
/* Host only (firmware/app/guided_heap.c): the ILC's storage from the heap (VI_E_SYS without memory);
 * vi_guided_free gives it back. */
int vi_guided_init(vi_guided_state *s, const vi_guided_params *p, const double q_rad[7]);
void vi_guided_free(vi_guided_state *s);
int vi_guided_step(vi_guided_state *s, const vi_guided_params *p, const vi_guided_step_input *in,
                   vi_guided_step_output *out);

#ifdef __cplusplus
}
#endif
#endif
