/* Guided-mode parameters shared by the C tests: admittance M 5 kg, B 50 Ns/m; impedance 2000 N/m,
 * 120 Ns/m, 30 Nm/rad, 2 Nms/rad; paper 2's velocity law a 500, b 3, c 50; 5 Ns/m transparent damping;
 * paper 2's iteration rule at 1 cm/s and 0.5 s; the law on all three axes; 60 N wrench bound; nullspace posture q_ns;
 * Panda chain. */
#ifndef VI_TEST_GUIDED_PARAMS_H
#define VI_TEST_GUIDED_PARAMS_H

#include <string.h>

#include "core/guided_step.h"

static vi_guided_params guided_test_params(vi_guided_law law, vi_guided_base base, const double q_ns[7])
{
    vi_guided_params p;
    memset(&p, 0, sizeof p);
    p.admittance = (vi_admittance_params){{5, 5, 5}, {50, 50, 50}, 1e-3};
    for (int i = 0; i < 3; ++i) {
        p.K[7 * i] = 2000;
        p.D[7 * i] = 120;
        p.K[7 * (i + 3)] = 30;
        p.D[7 * (i + 3)] = 2;
        p.velocity.a[i] = 500;
        p.velocity.b[i] = 3;
        p.velocity.c[i] = 50;
        p.law_axis[i] = 1;
    }
    p.law = law;
    p.base = base;
    p.D_transparent_Ns_m = 5;
    p.iteration_speed_m_s = 0.01;
    p.iteration_still_s = 0.5;
    p.wrench_bound_N = 60;
    memcpy(p.impedance.q_ns_rad, q_ns, 7 * sizeof *q_ns);
    p.impedance.pinv_damping = 1e-3;
    vi_output_chain_panda(&p.chain, 1e-3);
    return p;
}

#endif
