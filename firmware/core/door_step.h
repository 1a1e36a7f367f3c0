/* The controller's step in door mode (paper 1): GMR of the measured TCP position (or, gmr_desired, the
 * planner's desired one) -> CDS -> impedance (Case 1: LQR, Case 2: scaled
 * CDS with damping ratio zeta, Case 3: constant CDS through the LQR) -> energy tank -> Cartesian
 * impedance (eq. 25, or eq. 24 with its feedforward) -> output chain. A pure function of (state, params, input); the
 * GMR model and the LQR table are loaded/solved at init and only read here. No allocation. */
#ifndef VI_DOOR_STEP_H
#define VI_DOOR_STEP_H

#include <stdint.h>

#include "laws/cartesian_impedance.h"
#include "laws/energy_tank.h"
#include "laws/gmr.h"
#include "laws/lqr_gains.h"
#include "laws/output_chain.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { VI_CASE_GMR_LQR = 1, VI_CASE_GMR_SCALED = 2, VI_CASE_CONST_LQR = 3 } vi_impedance_case;
/* The impedance law: eq. 25 (v_d = 0: F = -D J dq + K e, what paper 1 ran) or the full eq. 24 (the planner's
 * v_d in the damping term and the feedforward Lambda a_d + mu v_d). */
typedef enum { VI_DOOR_LAW_EQ25 = 0, VI_DOOR_LAW_EQ24 = 1 } vi_door_law;

typedef struct vi_door_params {
    vi_impedance_case impedance_case;
    vi_door_law law;
    int gmr_desired;   /* 0: GMR of the measured TCP position (paper 1); 1: of the desired one */
    double r;          /* LQR control weight (paper 1: 1e-6) */
    double scale;      /* Case 2: K = scale * CDS (paper 1: 1040.37) */
    double zeta;       /* Case 2: damping ratio (1/sqrt(2)) */
    double Q_const[9]; /* Case 3: the constant CDS */
    double q_rot[3];   /* rotational LQR weights (constant) */
    double K_c[36];    /* constant part of the stiffness for the tank (K_var = K - K_c; paper 1: the
                          average stiffness along the path of each case) */
    vi_impedance_params impedance;
    vi_tank_params tank;
    vi_output_chain_params chain;
} vi_door_params;

typedef struct vi_door_state {
    const vi_gmr_model *gmr; /* loaded at init (Cases 1, 2) */
    const vi_lqr_table *lqr; /* solved at init (Cases 1, 3, rotation) */
    vi_tank_state tank;
    vi_output_chain_state chain;
    double cds[9]; /* last CDS (held while the GMR input is frozen) */
    int cds_valid; /* cds holds an evaluation (zero-initialise the state) */
} vi_door_state;

typedef struct vi_door_input {
    double q_rad[7], dq_rad_s[7];
    double O_p_d_m[3], O_R_d[9], O_v_d[6], O_a_d[6]; /* desired pose, twist and its rate (eq. 24) */
    int gmr_frozen;                                  /* 1: keep the last CDS (the end effector stands still) */
    uint32_t faults_in;                              /* faults detected elsewhere (stale frames, ...) */
} vi_door_input;

typedef struct vi_door_output {
    double tau_Nm[7];    /* after the output chain */
    double K[36], D[36]; /* impedance applied this step */
    vi_impedance_output impedance;
    vi_tank_output tank;
    uint32_t faults; /* latched (vi_fault) */
    uint32_t status; /* this step's vi_status bits (TANK_DEPLETED) */
} vi_door_output;

/* VI_OK, or the first law's error code (the output chain still produced a safe command). */
int vi_door_step(vi_door_state *s, const vi_door_params *p, const vi_door_input *in, vi_door_output *out);

#ifdef __cplusplus
}
#endif
#endif
