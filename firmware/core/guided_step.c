#include "core/guided_step.h"

#include <math.h>
#include <string.h>

#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "common/vi_finite.h"
#include "robot/panda_dynamics.h"
#include "robot/panda_kinematics.h"

/* eq. 5's M for this step into s->O_M_kg; at a singular q the arm's last inertia is kept (VI_E_ARG) */
static int eq5_inertia(vi_guided_state *s, const vi_guided_params *p, const double q_rad[7])
{
    if (p->inertia == VI_INERTIA_CONSTANT) {
        const double *m = p->admittance.M_kg;
        const double M[9] = {m[0], 0, 0, 0, m[1], 0, 0, 0, m[2]};
        memcpy(s->O_M_kg, M, sizeof M);
        return VI_OK;
    }
    double Lambda[36];
    if (vi_panda_cartesian_inertia(q_rad, VI_PANDA_TCP, Lambda) != VI_OK) return VI_E_ARG;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) s->O_M_kg[3 * i + j] = Lambda[6 * i + j];
    return VI_OK;
}

int vi_guided_init_in(vi_guided_state *s, const vi_guided_params *p, const double q_rad[7],
                      const vi_ilc_storage *ilc_mem)
{
    if (!vi_all_finite(q_rad, 7) || !(p->wrench_bound_N > 0.0) || !vi_all_finite(p->K, 36) ||
        !vi_all_finite(p->D, 36) || !(p->D_transparent_Ns_m >= 0.0) || !(p->iteration_speed_m_s > 0.0) ||
        !(p->iteration_still_s > 0.0) || !(p->iteration_min_s >= 0.0) ||
        (p->law == VI_LAW_ILC &&
         !((double)p->ilc.hold_steps * p->admittance.dt_s >= p->iteration_still_s + p->iteration_min_s)))
        return VI_E_ARG;
    memset(s, 0, sizeof *s);
    vi_panda_fk(q_rad, VI_PANDA_TCP, s->O_p_r_m, s->O_R_r);
    memcpy(s->O_p_start_m, s->O_p_r_m, sizeof s->O_p_start_m);
    int rc = vi_admittance_init(&s->admittance, &p->admittance, s->O_p_r_m, NULL);
    if (rc == VI_OK) rc = eq5_inertia(s, p, q_rad);
    if (rc == VI_OK) rc = vi_adaptive_init(&s->gains, NULL);
    if (rc == VI_OK && p->law == VI_LAW_ILC) rc = ilc_mem ? vi_ilc_init_in(&s->ilc, &p->ilc, ilc_mem) : VI_E_ARG;
    if (rc != VI_OK) return rc;
    vi_output_chain_init(&s->chain);
    return VI_OK;
}

/* paper 2's end-of-iteration rule: still for iteration_still_s ends one (T_i was the spell's start: the
 * ILC takes back what it learned since), moving again begins the next; a movement shorter than iteration_min_s
 * was none (its count undone, all it learned taken back) */
static int detect_iteration(vi_guided_state *s, const vi_guided_params *p, double speed)
{
    const double dt = p->admittance.dt_s;
    int rc = VI_OK;
    s->iteration_steps++;
    if (speed < p->iteration_speed_m_s) {
        s->still_steps++;
        if (s->moving && (double)s->still_steps * dt >= p->iteration_still_s - 0.5 * dt) {
            s->moving = 0;
            const int none = (double)(s->iteration_steps - s->still_steps + 1) * dt < p->iteration_min_s - 0.5 * dt;
            if (s->ilc.profile)
                rc = vi_ilc_end_iteration(&s->ilc, &p->ilc, none ? s->iteration_steps : s->still_steps - 1);
            if (none) {
                s->iteration--;
                if (s->ilc.profile) s->ilc.iteration--;
            }
        }
    } else {
        s->still_steps = 0;
        if (!s->moving) {
            s->moving = 1;
            s->iteration++;
            s->iteration_steps = 0;
            if (s->ilc.profile) vi_ilc_begin_iteration(&s->ilc);
        }
    }
    return rc;
}

static int law_force(vi_guided_state *s, const vi_guided_params *p, const vi_impedance_output *imp, const double J[42],
                     const double dq[7], vi_guided_step_output *out)
{
    vi_guided_input gi;
    double v[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 7; ++j) v[i] += J[7 * i + j] * dq[j];
    const int rc_it = detect_iteration(s, p, sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    for (int i = 0; i < 3; ++i) {
        const double on = p->law_axis[i] ? 1.0 : 0.0;
        gi.x_m[i] = on * (imp->O_p_m[i] - s->O_p_start_m[i]);
        gi.dx_m_s[i] = on * v[i];
        gi.x_r_m[i] = on * (s->O_p_r_m[i] - s->O_p_start_m[i]);
        gi.dx_r_m_s[i] = on * s->O_v_r_m_s[i];
        v[i] *= on;
    }
    vi_guided_output go;
    memset(&go, 0, sizeof go);
    int rc = rc_it;
    switch (p->law) {
    case VI_LAW_OFF: break;
    case VI_LAW_VELOCITY: rc = vi_velocity_law_step(&p->velocity, v, go.u_N); break;
    case VI_LAW_ADAPTIVE: rc = vi_adaptive_step(&s->gains, &p->adaptive, &gi, &go); break;
    case VI_LAW_ILC:
        if (s->moving || s->iteration) {
            const int r = vi_ilc_step(&s->ilc, &p->ilc, &gi, &go);
            if (rc == VI_OK) rc = r;
        }
        break;
    }
    memcpy(out->O_u_N, go.u_N, sizeof out->O_u_N);
    memcpy(out->O_d_hat_N, go.d_hat_N, sizeof out->O_d_hat_N);
    out->iteration = s->iteration;
    return rc;
}

int vi_guided_step(vi_guided_state *s, const vi_guided_params *p, const vi_guided_step_input *in,
                   vi_guided_step_output *out)
{
    uint32_t faults = in->faults_in;
    int rc = VI_OK;
    memset(out->O_u_N, 0, sizeof out->O_u_N);
    memset(out->O_d_hat_N, 0, sizeof out->O_d_hat_N);
    out->iteration = s->iteration;
    out->status = 0;
    if (in->follow) {
        double f[3] = {0, 0, 0};
        const double mag = sqrt(in->O_f_h_N[0] * in->O_f_h_N[0] + in->O_f_h_N[1] * in->O_f_h_N[1] +
                                in->O_f_h_N[2] * in->O_f_h_N[2]);
        if (!(mag <= p->wrench_bound_N))
            out->status |= VI_STATUS_WRENCH_BOUND; /* also NaN: not followed */
        else
            memcpy(f, in->O_f_h_N, sizeof f);
        rc = eq5_inertia(s, p, in->q_rad); /* singular: last step's M is kept, and LAW_INPUT latches */
        const int rc_adm = vi_admittance_step_inertia(&s->admittance, &p->admittance, s->O_M_kg, f, s->O_p_r_m,
                                                      s->O_v_r_m_s);
        if (rc == VI_OK) rc = rc_adm;
    } else {
        memset(s->O_v_r_m_s, 0, sizeof s->O_v_r_m_s);
    }
    const int transparent = in->follow && p->base == VI_BASE_TRANSPARENT;
    vi_impedance_input imp;
    memcpy(imp.q_rad, in->q_rad, sizeof imp.q_rad);
    memcpy(imp.dq_rad_s, in->dq_rad_s, sizeof imp.dq_rad_s);
    memcpy(imp.O_p_d_m, s->O_p_r_m, sizeof imp.O_p_d_m);
    memcpy(imp.O_R_d, s->O_R_r, sizeof imp.O_R_d);
    memset(imp.O_v_d, 0, sizeof imp.O_v_d);
    memset(imp.O_F_ff, 0, sizeof imp.O_F_ff);
    memcpy(imp.K, p->K, sizeof imp.K);
    memcpy(imp.D, p->D, sizeof imp.D);
    if (transparent) { /* no translational spring, only damping against the TCP velocity */
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 6; ++j) imp.K[6 * i + j] = imp.D[6 * i + j] = 0.0;
        for (int i = 0; i < 3; ++i) imp.D[7 * i] = p->D_transparent_Ns_m;
    } else {
        memcpy(imp.O_v_d, s->O_v_r_m_s, sizeof s->O_v_r_m_s);
    }
    const int rc_imp = vi_impedance_step(&p->impedance, &imp, &out->impedance);
    if (rc == VI_OK) rc = rc_imp;
    memcpy(out->K, imp.K, sizeof out->K);
    memcpy(out->D, imp.D, sizeof out->D);
    if (in->follow && rc_imp == VI_OK) {
        const int rc_law = law_force(s, p, &out->impedance, out->impedance.O_J, in->dq_rad_s, out);
        if (rc == VI_OK) rc = rc_law;
        for (int j = 0; j < 7; ++j) /* tau += J_v^T u */
            for (int i = 0; i < 3; ++i) out->impedance.tau_Nm[j] += out->impedance.O_J[7 * i + j] * out->O_u_N[i];
    }
    const uint32_t latch = faults | (rc != VI_OK ? VI_FAULT_LAW_INPUT : 0u);
    vi_output_chain_step(&s->chain, &p->chain, out->impedance.tau_Nm, latch, out->tau_Nm);
    out->faults = s->chain.faults;
    return rc;
}
