#include "golden_sets.h"

#include <math.h>
#include <string.h>

#include "laws/cartesian_impedance.h"
#include "robot/panda_kinematics.h"

void golden_joint_state(const int32_t counts[14], double q_rad[7], double dq_rad_s[7])
{
    for (int i = 0; i < 7; ++i) {
        q_rad[i] = (double)counts[i] * 1e-06;
        dq_rad_s[i] = (double)counts[7 + i] * 1e-05;
    }
}

void golden_libm(const double ab[2], double out[GOLDEN_LIBM_OUT])
{
    const double a = ab[0], b = ab[1];
    out[0] = sin(a), out[1] = cos(a), out[2] = exp(b), out[3] = log(fabs(b)), out[4] = atan2(a, b),
    out[5] = sqrt(fabs(b));
}

void golden_fk(const double q_rad[7], double out[GOLDEN_FK_OUT])
{
    vi_panda_fk_jacobian(q_rad, VI_PANDA_TCP, out, out + 3, out + 12);
}

void golden_gmr(const vi_gmr_model *m, const double x_m[3], double out[GOLDEN_GMR_OUT])
{
    vi_gmr_cds(m, x_m, out, NULL);
}

int golden_lqr_table(vi_lqr_table *t) { return vi_lqr_table_init(t, 1e-3, 1.0, 1e12, 1201); }

void golden_lqr(const vi_lqr_table *t, const double Q[9], double out[GOLDEN_LQR_OUT])
{
    vi_lqr_gains(t, Q, 1e-6, out, out + 9);
}

void golden_impedance(const vi_impedance_params *p, const double in[GOLDEN_IMP_IN], double out[GOLDEN_IMP_OUT])
{
    vi_impedance_input x;
    memset(x.O_F_ff, 0, sizeof x.O_F_ff);
    const double *v = in;
    memcpy(x.q_rad, v, sizeof x.q_rad), v += 7;
    memcpy(x.dq_rad_s, v, sizeof x.dq_rad_s), v += 7;
    memcpy(x.O_p_d_m, v, sizeof x.O_p_d_m), v += 3;
    memcpy(x.O_R_d, v, sizeof x.O_R_d), v += 9;
    memcpy(x.O_v_d, v, sizeof x.O_v_d), v += 6;
    memcpy(x.K, v, sizeof x.K), v += 36;
    memcpy(x.D, v, sizeof x.D);
    static vi_impedance_output y;
    vi_impedance_step(p, &x, &y);
    memcpy(out, y.tau_Nm, sizeof y.tau_Nm);
    memcpy(out + 7, y.O_F, sizeof y.O_F);
}

void golden_tank(vi_tank_state *s, const vi_tank_params *p, const double in[GOLDEN_TANK_IN],
                 double out[GOLDEN_TANK_OUT])
{
    vi_tank_input x;
    memcpy(x.v_err, in, sizeof x.v_err);
    memcpy(x.e, in + 6, sizeof x.e);
    memcpy(x.D, in + 12, sizeof x.D);
    memcpy(x.K_var, in + 48, sizeof x.K_var);
    vi_tank_output y;
    vi_tank_step(s, p, &x, &y);
    const double o[GOLDEN_TANK_OUT] = {y.varying_on, y.stored_J, y.delivered_J, y.spilled_J, s->T_J};
    memcpy(out, o, sizeof o);
}

void golden_chain(vi_output_chain_state *s, const vi_output_chain_params *p, const double in[GOLDEN_CHAIN_IN],
                  double out[GOLDEN_CHAIN_OUT])
{
    vi_output_chain_step(s, p, in, 0, out);
}

void golden_velocity(const vi_velocity_law_params *p, const double in[GOLDEN_VEL_IN], double out[GOLDEN_VEL_OUT])
{
    vi_velocity_law_step(p, in, out);
}

static void learn_input(const double in[GOLDEN_LEARN_IN], vi_guided_input *x)
{
    memcpy(x->x_m, in, sizeof x->x_m);
    memcpy(x->dx_m_s, in + 3, sizeof x->dx_m_s);
    memcpy(x->x_r_m, in + 6, sizeof x->x_r_m);
    memcpy(x->dx_r_m_s, in + 9, sizeof x->dx_r_m_s);
}

void golden_adaptive(vi_guided_gains *s, const vi_adaptive_params *p, const double in[GOLDEN_LEARN_IN],
                     double out[GOLDEN_LEARN_OUT])
{
    vi_guided_input x;
    learn_input(in, &x);
    vi_guided_output y;
    vi_adaptive_step(s, p, &x, &y);
    memcpy(out, y.u_N, sizeof y.u_N);
    memcpy(out + 3, y.d_hat_N, sizeof y.d_hat_N);
}

void golden_ilc(vi_ilc_state *s, const vi_ilc_params *p, const double in[GOLDEN_LEARN_IN], double out[GOLDEN_LEARN_OUT])
{
    vi_guided_input x;
    learn_input(in, &x);
    vi_guided_output y;
    vi_ilc_step(s, p, &x, &y);
    memcpy(out, y.u_N, sizeof y.u_N);
    memcpy(out + 3, y.d_hat_N, sizeof y.d_hat_N);
}

void golden_door_step(vi_door_mode *m, const int32_t counts[GOLDEN_DOOR_IN], double out[GOLDEN_DOOR_OUT])
{
    double q[7], dq[7];
    golden_joint_state(counts, q, dq);
    vi_door_mode_step(m, q, dq, 0);
    memcpy(out, m->out.tau_Nm, sizeof m->out.tau_Nm);
    for (int i = 0; i < 3; ++i) out[7 + i] = m->out.K[7 * i];
    out[10] = m->door_s.tank.T_J;
}

void golden_guided_step(vi_guided_state *s, const vi_guided_params *p, const int32_t counts[GOLDEN_GUIDED_IN],
                        double out[GOLDEN_GUIDED_OUT])
{
    vi_guided_step_input in;
    golden_joint_state(counts, in.q_rad, in.dq_rad_s);
    for (int i = 0; i < 3; ++i) in.O_f_h_N[i] = (double)counts[14 + i] * 0.001;
    in.follow = 1;
    in.faults_in = 0;
    static vi_guided_step_output y;
    vi_guided_step(s, p, &in, &y);
    memcpy(out, y.tau_Nm, sizeof y.tau_Nm);
    memcpy(out + 7, y.O_u_N, sizeof y.O_u_N);
    memcpy(out + 10, y.O_d_hat_N, sizeof y.O_d_hat_N);
}
