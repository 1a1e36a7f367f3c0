/* The golden-vector sets of the Cortex-M7 check: each a function from inputs to outputs, the same source
 * compiled for the host (golden_gen.cpp writes its outputs as the golden vectors) and for the target
 * (replay.c computes them again and compares), so both sides call the core exactly alike. */
#ifndef VI_GOLDEN_SETS_H
#define VI_GOLDEN_SETS_H

#include <stdint.h>

#include "core/door_mode.h"
#include "core/guided_step.h"
#include "laws/gmr.h"
#include "laws/lqr_gains.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
    GOLDEN_LIBM_OUT = 6,        /* sin a, cos a, exp b, log |b|, atan2(a, b), sqrt |b| */
    GOLDEN_FK_OUT = 3 + 9 + 42, /* TCP p [m], R, J (6x7) */
    GOLDEN_GMR_OUT = 9,         /* CDS at a TCP position */
    GOLDEN_LQR_OUT = 18,        /* K, D (3x3 each) for a Q */
    GOLDEN_IMP_IN = 7 + 7 + 3 + 9 + 6 + 36 + 36,
    GOLDEN_IMP_OUT = 7 + 6,        /* tau [Nm], task wrench [N, Nm] (eq. 25 of paper 1's impedance law) */
    GOLDEN_DOOR_IN = 14,           /* q, dq as CAN counts (1e-6 rad, 1e-5 rad/s) */
    GOLDEN_DOOR_OUT = 7 + 3 + 1,   /* tau after the output chain, K's diagonal (translation) [N/m], tank [J] */
    GOLDEN_GUIDED_IN = 17,         /* q, dq, F_h as CAN counts (1e-3 N) */
    GOLDEN_GUIDED_OUT = 7 + 3 + 3, /* tau, the law's force u [N], learned disturbance [N] */
    GOLDEN_LAW_STEPS = 500,        /* the single laws: a sequence of synthetic inputs each (flash: 4 MiB in all) */
    GOLDEN_TANK_IN = 6 + 6 + 36 + 36,
    GOLDEN_TANK_OUT = 5, /* out: varying on, stored, delivered, spilled, T [J] */
    GOLDEN_CHAIN_IN = 7,
    GOLDEN_CHAIN_OUT = 7,
    GOLDEN_VEL_IN = 3,
    GOLDEN_VEL_OUT = 3,
    GOLDEN_LEARN_IN = 12,
    GOLDEN_LEARN_OUT = 6,      /* x, x', x_r, x_r' -> u, d^ */
    GOLDEN_ILC_SAMPLES = 5001, /* the ILC profile's storage: path_max 0.2 m at 40 um (golden_gen.cpp) */
    GOLDEN_ILC_HOLD = 2001,
};

/* CAN counts to values, as the DBC codec decodes them */
void golden_joint_state(const int32_t counts[14], double q_rad[7], double dq_rad_s[7]);

/* the C library's functions the core calls, on the host's glibc and the target's newlib */
void golden_libm(const double ab[2], double out[GOLDEN_LIBM_OUT]);
void golden_fk(const double q_rad[7], double out[GOLDEN_FK_OUT]);
void golden_gmr(const vi_gmr_model *m, const double x_m[3], double out[GOLDEN_GMR_OUT]);
int golden_lqr_table(vi_lqr_table *t); /* the controller's table: dt 1 ms, s in [1, 1e12], 1201 points */
void golden_lqr(const vi_lqr_table *t, const double Q[9], double out[GOLDEN_LQR_OUT]);
void golden_impedance(const vi_impedance_params *p, const double in[GOLDEN_IMP_IN], double out[GOLDEN_IMP_OUT]);
/* one step of each law alone (eqs. 26-27 tank, output chain, paper 2's velocity law, eqs. 11-12, 20-21) */
void golden_tank(vi_tank_state *s, const vi_tank_params *p, const double in[GOLDEN_TANK_IN],
                 double out[GOLDEN_TANK_OUT]);
void golden_chain(vi_output_chain_state *s, const vi_output_chain_params *p, const double in[GOLDEN_CHAIN_IN],
                  double out[GOLDEN_CHAIN_OUT]);
void golden_velocity(const vi_velocity_law_params *p, const double in[GOLDEN_VEL_IN], double out[GOLDEN_VEL_OUT]);
void golden_adaptive(vi_guided_gains *s, const vi_adaptive_params *p, const double in[GOLDEN_LEARN_IN],
                     double out[GOLDEN_LEARN_OUT]);
void golden_ilc(vi_ilc_state *s, const vi_ilc_params *p, const double in[GOLDEN_LEARN_IN],
                double out[GOLDEN_LEARN_OUT]);
/* one step of the door mode (FK, planner, GMR, LQR, tank, impedance, output chain) */
void golden_door_step(vi_door_mode *m, const int32_t counts[GOLDEN_DOOR_IN], double out[GOLDEN_DOOR_OUT]);
/* one step of the guided mode with its law (velocity, adaptive or ILC) */
void golden_guided_step(vi_guided_state *s, const vi_guided_params *p, const int32_t counts[GOLDEN_GUIDED_IN],
                        double out[GOLDEN_GUIDED_OUT]);

#ifdef __cplusplus
}
#endif
#endif
