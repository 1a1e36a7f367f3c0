#include "core/door_step.h"

#include <string.h>

#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "robot/panda_dynamics.h"
#include "robot/panda_kinematics.h"

/* 6x6 row-major from translational and rotational 3x3 blocks */
static void blocks(const double t[9], const double r[9], double out[36])
{
    memset(out, 0, 36 * sizeof *out);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            out[6 * i + j] = t[3 * i + j];
            out[6 * (i + 3) + j + 3] = r[3 * i + j];
        }
}

static int translational(vi_door_state *s, const vi_door_params *p, const vi_door_input *in, double K[9], double D[9])
{
    int rc = VI_OK;
    /* frozen: the last CDS holds; there is none before the first evaluation. The GMR's input is the task
     * state, the measured TCP position (paper 1), or the planner's desired one (gmr_desired) */
    if (p->impedance_case != VI_CASE_CONST_LQR && (!in->gmr_frozen || !s->cds_valid)) {
        double O_p_m[3], O_R[9];
        if (!p->gmr_desired) vi_panda_fk(in->q_rad, VI_PANDA_TCP, O_p_m, O_R);
        rc = vi_gmr_cds(s->gmr, p->gmr_desired ? in->O_p_d_m : O_p_m, s->cds, NULL);
        if (rc != VI_OK) return rc;
        s->cds_valid = 1;
    }
    switch (p->impedance_case) {
    case VI_CASE_GMR_LQR: return vi_lqr_gains(s->lqr, s->cds, p->r, K, D);
    case VI_CASE_GMR_SCALED: return vi_impedance_scaled(s->cds, p->scale, p->zeta, K, D);
    case VI_CASE_CONST_LQR: return vi_lqr_gains(s->lqr, p->Q_const, p->r, K, D);
    }
    return VI_E_ARG;
}

int vi_door_step(vi_door_state *s, const vi_door_params *p, const vi_door_input *in, vi_door_output *out)
{
    const uint32_t faults = in->faults_in;
    out->status = 0;
    double Kt[9], Dt[9], Kr[9] = {0}, Dr[9] = {0};
    int rc = translational(s, p, in, Kt, Dt);
    for (int i = 0; i < 3 && rc == VI_OK; ++i)
        rc = vi_lqr_table_gains(s->lqr, p->q_rot[i] / p->r, &Kr[4 * i], &Dr[4 * i]);
    blocks(Kt, Kr, out->K);
    blocks(Dt, Dr, out->D);

    vi_impedance_input imp;
    memcpy(imp.q_rad, in->q_rad, sizeof imp.q_rad);
    memcpy(imp.dq_rad_s, in->dq_rad_s, sizeof imp.dq_rad_s);
    memcpy(imp.O_p_d_m, in->O_p_d_m, sizeof imp.O_p_d_m);
    memcpy(imp.O_R_d, in->O_R_d, sizeof imp.O_R_d);
    memset(imp.O_v_d, 0, sizeof imp.O_v_d);
    memset(imp.O_F_ff, 0, sizeof imp.O_F_ff);
    if (p->law == VI_DOOR_LAW_EQ24) {
        memcpy(imp.O_v_d, in->O_v_d, sizeof imp.O_v_d);
        const int rc_ff = vi_panda_task_feedforward(in->q_rad, in->dq_rad_s, VI_PANDA_TCP, in->O_v_d, in->O_a_d,
                                                    imp.O_F_ff);
        if (rc == VI_OK) rc = rc_ff;
    }
    memcpy(imp.K, out->K, sizeof imp.K);
    memcpy(imp.D, out->D, sizeof imp.D);
    int rc_imp = vi_impedance_step(&p->impedance, &imp, &out->impedance);
    if (rc == VI_OK) rc = rc_imp;

    /* the tank pays for K - K_c; when it cannot, that part's torque J^T (K_var e) is taken back out */
    vi_tank_input tank_in;
    memcpy(tank_in.v_err, out->impedance.v_err, sizeof tank_in.v_err);
    memcpy(tank_in.e, out->impedance.e, sizeof tank_in.e);
    memcpy(tank_in.D, out->D, sizeof tank_in.D);
    for (int i = 0; i < 36; ++i) tank_in.K_var[i] = out->K[i] - p->K_c[i];
    const int rc_tank = vi_tank_step(&s->tank, &p->tank, &tank_in, &out->tank);
    if (rc == VI_OK) rc = rc_tank;
    if (!out->tank.varying_on) {
        out->status |= (rc_tank == VI_OK) ? VI_STATUS_TANK_DEPLETED : 0u;
        double F_var[6];
        for (int i = 0; i < 6; ++i) {
            F_var[i] = 0.0;
            for (int j = 0; j < 6; ++j) F_var[i] += tank_in.K_var[6 * i + j] * out->impedance.e[j];
        }
        for (int j = 0; j < 7; ++j)
            for (int i = 0; i < 6; ++i) out->impedance.tau_Nm[j] -= out->impedance.O_J[7 * i + j] * F_var[i];
        for (int i = 0; i < 6; ++i) out->impedance.O_F[i] -= F_var[i]; /* the wrench commanded */
        for (int i = 0; i < 36; ++i) out->K[i] = p->K_c[i];
    }
    /* a depleted tank is a status, not latched into a stop: the robot keeps K_c */
    const uint32_t latch = faults | (rc != VI_OK ? VI_FAULT_LAW_INPUT : 0u);
    vi_output_chain_step(&s->chain, &p->chain, out->impedance.tau_Nm, latch, out->tau_Nm);
    out->faults = s->chain.faults;
    return rc;
}
