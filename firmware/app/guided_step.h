/* The controller's step in hold and guided modes: a constant Cartesian impedance (eq. 25 with fixed K, D
 * and the nullspace posture term) about a reference, then the output chain. Hold: the reference is the
 * pose at entry. Guided (paper 2, law = off): the reference position is the admittance x_r of the
 * measured human force (eq. 5, M x_r'' + B x_r' = f_h), the orientation the one at entry; the robot so
 * renders the chosen M and B whatever its own arm inertia, and the learning laws of the next step add
 * their force u on top. A pure function of (state, params, input); no allocation. */
#ifndef VI_GUIDED_STEP_H
#define VI_GUIDED_STEP_H

#include <stdint.h>

#include "laws/cartesian_impedance.h"
#include "laws/guided_laws.h"
#include "laws/output_chain.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vi_guided_params {
    vi_admittance_params admittance;
    double K[36], D[36];              /* constant impedance about the reference, 6x6 row-major */
    double wrench_bound_N;            /* |f_h| above it: the force is not followed, a fault bit is set */
    vi_impedance_params impedance;
    vi_output_chain_params chain;
} vi_guided_params;

typedef struct vi_guided_state {
    vi_admittance_state admittance;
    double O_p_r_m[3], O_v_r_m_s[3];  /* the reference */
    double O_R_r[9];
    vi_output_chain_state chain;
} vi_guided_state;

typedef struct vi_guided_step_input {
    double q_rad[7], dq_rad_s[7];
    double O_f_h_N[3];                /* measured human force at the TCP (FtWrench) */
    int follow;                       /* 1: guided, 0: hold */
    uint32_t faults_in;
} vi_guided_step_input;

typedef struct vi_guided_step_output {
    double tau_Nm[7];
    vi_impedance_output impedance;
    uint32_t faults;                  /* latched chain faults | this step's wrench fault */
} vi_guided_step_output;

/* Reference at the TCP pose of q, at rest. VI_E_ARG on bad parameters. */
int vi_guided_init(vi_guided_state *s, const vi_guided_params *p, const double q_rad[7]);
int vi_guided_step(vi_guided_state *s, const vi_guided_params *p, const vi_guided_step_input *in, vi_guided_step_output *out);

#ifdef __cplusplus
}
#endif
#endif
