#include "core/door_mode.h"

#include <string.h>

#include "common/vi_error.h"
#include "robot/panda_kinematics.h"

static int refuse(const char **why, const char *text)
{
    if (why) *why = text;
    return VI_E_ARG;
}

int vi_door_mode_init(vi_door_mode *m, const vi_door_mode_config *c, const vi_gmr_model *gmr, const vi_lqr_table *lqr,
                      const double q_rad[7], const char **why)
{
    memset(m, 0, sizeof *m);
    m->door_p = c->door;
    double K3[9], D3[9];
    if (m->door_p.impedance_case == VI_CASE_CONST_LQR &&
        vi_lqr_gains(lqr, m->door_p.Q_const, m->door_p.r, K3, D3) != VI_OK)
        return refuse(why, "door.case3_cds must be positive definite with eigenvalues / r inside the gain table");
    if (m->door_p.impedance_case != VI_CASE_CONST_LQR && !gmr)
        return refuse(why, "door.model: Cases 1 and 2 need a GMR model");
    /* the constant part: K_c translational, and the (constant) rotational LQR stiffness */
    memset(m->door_p.K_c, 0, sizeof m->door_p.K_c);
    for (int i = 0; i < 3; ++i) {
        double k, d;
        if (vi_lqr_table_gains(lqr, m->door_p.q_rot[i] / m->door_p.r, &k, &d) != VI_OK)
            return refuse(why, "door.q_rot / door.r outside the gain table");
        for (int j = 0; j < 3; ++j) m->door_p.K_c[6 * i + j] = c->K_c_N_m[3 * i + j];
        m->door_p.K_c[7 * (i + 3)] = k;
    }
    m->door_p.impedance = c->impedance;
    memcpy(m->door_p.impedance.q_ns_rad, q_rad, sizeof m->door_p.impedance.q_ns_rad); /* the start posture */
    m->door_p.tank.dt_s = c->dt_s;
    vi_output_chain_panda(&m->door_p.chain, c->dt_s);
    m->door_s.gmr = gmr;
    m->door_s.lqr = lqr;
    if (vi_tank_init(&m->door_s.tank, &m->door_p.tank, c->tank_T0_J) != VI_OK)
        return refuse(why, "door.tank_*: bad tank levels");
    vi_output_chain_init(&m->door_s.chain);
    m->task_p = c->task;
    m->task_p.dt_s = c->dt_s;
    double p[3], R[9];
    vi_panda_fk(q_rad, VI_PANDA_TCP, p, R);
    if (vi_door_task_init(&m->task_s, &m->task_p, p, R) != VI_OK) return refuse(why, "door: bad task parameters");
    return VI_OK;
}

int vi_door_mode_step(vi_door_mode *m, const double q_rad[7], const double dq_rad_s[7], uint32_t faults_in)
{
    double p[3], R[9], J[42], v[3] = {0, 0, 0};
    vi_panda_fk_jacobian(q_rad, VI_PANDA_TCP, p, R, J);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 7; ++j) v[i] += J[7 * i + j] * dq_rad_s[j];
    vi_door_task_step(&m->task_s, &m->task_p, p, v, &m->task);
    vi_door_input in;
    memcpy(in.q_rad, q_rad, sizeof in.q_rad);
    memcpy(in.dq_rad_s, dq_rad_s, sizeof in.dq_rad_s);
    memcpy(in.O_p_d_m, m->task.O_p_d_m, sizeof in.O_p_d_m);
    memcpy(in.O_R_d, m->task.O_R_d, sizeof in.O_R_d);
    memcpy(in.O_v_d, m->task.O_v_d, sizeof in.O_v_d);
    memcpy(in.O_a_d, m->task.O_a_d, sizeof in.O_a_d);
    in.gmr_frozen = m->task.gmr_frozen;
    in.faults_in = faults_in;
    return vi_door_step(&m->door_s, &m->door_p, &in, &m->out);
}
