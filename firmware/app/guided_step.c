#include "app/guided_step.h"

#include <math.h>
#include <string.h>

#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "common/vi_finite.h"
#include "robot/panda_kinematics.h"

int vi_guided_init(vi_guided_state *s, const vi_guided_params *p, const double q_rad[7])
{
    if (!vi_all_finite(q_rad, 7) || !(p->wrench_bound_N > 0.0) || !vi_all_finite(p->K, 36) || !vi_all_finite(p->D, 36))
        return VI_E_ARG;
    memset(s, 0, sizeof *s);
    vi_panda_fk(q_rad, VI_PANDA_TCP, s->O_p_r_m, s->O_R_r);
    const int rc = vi_admittance_init(&s->admittance, &p->admittance, s->O_p_r_m, NULL);
    if (rc != VI_OK) return rc;
    vi_output_chain_init(&s->chain);
    return VI_OK;
}

int vi_guided_step(vi_guided_state *s, const vi_guided_params *p, const vi_guided_step_input *in, vi_guided_step_output *out)
{
    uint32_t faults = in->faults_in;
    int rc = VI_OK;
    if (in->follow) {
        double f[3] = {0, 0, 0};
        const double mag = sqrt(in->O_f_h_N[0] * in->O_f_h_N[0] + in->O_f_h_N[1] * in->O_f_h_N[1] + in->O_f_h_N[2] * in->O_f_h_N[2]);
        if (!(mag <= p->wrench_bound_N)) faults |= VI_FAULT_WRENCH_BOUND;  /* also NaN: not followed */
        else memcpy(f, in->O_f_h_N, sizeof f);
        rc = vi_admittance_step(&s->admittance, &p->admittance, f, s->O_p_r_m, s->O_v_r_m_s);
    } else {
        memset(s->O_v_r_m_s, 0, sizeof s->O_v_r_m_s);
    }
    vi_impedance_input imp;
    memcpy(imp.q_rad, in->q_rad, sizeof imp.q_rad);
    memcpy(imp.dq_rad_s, in->dq_rad_s, sizeof imp.dq_rad_s);
    memcpy(imp.O_p_d_m, s->O_p_r_m, sizeof imp.O_p_d_m);
    memcpy(imp.O_R_d, s->O_R_r, sizeof imp.O_R_d);
    memset(imp.O_v_d, 0, sizeof imp.O_v_d);
    memcpy(imp.O_v_d, s->O_v_r_m_s, sizeof s->O_v_r_m_s);
    memcpy(imp.K, p->K, sizeof imp.K);
    memcpy(imp.D, p->D, sizeof imp.D);
    const int rc_imp = vi_impedance_step(&p->impedance, &imp, &out->impedance);
    if (rc == VI_OK) rc = rc_imp;
    const uint32_t latch = (faults & ~(uint32_t)VI_FAULT_WRENCH_BOUND) | (rc != VI_OK ? VI_FAULT_LAW_INPUT : 0u);
    vi_output_chain_step(&s->chain, &p->chain, out->impedance.tau_Nm, latch, out->tau_Nm);
    out->faults = s->chain.faults | (faults & VI_FAULT_WRENCH_BOUND);
    return rc;
}
