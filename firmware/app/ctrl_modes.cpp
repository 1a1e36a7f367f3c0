#include "app/ctrl_modes.hpp"

#include <cmath>
#include <cstring>

#include <Eigen/Dense>

extern "C" {
#include "common/vi_error.h"
#include "robot/panda_kinematics.h"
}

namespace varimp {
namespace {

constexpr int kDof = VI_PANDA_DOF;

void quat(const double R[9], double q[4])
{
    const Eigen::Matrix3d M = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R);
    const Eigen::Quaterniond e(M);
    q[0] = e.w();
    q[1] = e.x();
    q[2] = e.y();
    q[3] = e.z();
}

void diag6(double kt, double kr, double out[36])
{
    std::memset(out, 0, 36 * sizeof *out);
    for (int i = 0; i < 3; ++i) {
        out[7 * i] = kt;
        out[7 * (i + 3)] = kr;
    }
}

// the 6x6 impedance as telemetry's translational and rotational 3x3 blocks
void gains_copy(const double K[36], const double D[36], varimp_telemetry_t &tm)
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            tm.K_trans_N_m[3 * i + j] = K[6 * i + j];
            tm.K_rot_Nm_rad[3 * i + j] = K[6 * (i + 3) + j + 3];
            tm.D_trans_Ns_m[3 * i + j] = D[6 * i + j];
            tm.D_rot_Nms_rad[3 * i + j] = D[6 * (i + 3) + j + 3];
        }
}

// TCP pose, desired pose and errors as telemetry's
void pose_copy(const vi_impedance_output &imp, const double O_p_d_m[3], const double O_R_d[9], varimp_telemetry_t &tm)
{
    std::memcpy(tm.O_p_EE_m, imp.O_p_m, sizeof tm.O_p_EE_m);
    quat(imp.O_R, tm.O_quat_EE);
    for (int i = 0; i < 3; ++i) {
        tm.e_pos_m[i] = -imp.e[i];  // telemetry: p - p_d
        tm.e_rot_rad[i] = imp.e[3 + i];
    }
    std::memcpy(tm.O_p_EE_d_m, O_p_d_m, sizeof tm.O_p_EE_d_m);
    quat(O_R_d, tm.O_quat_EE_d);
    std::memcpy(tm.O_F_task_N, imp.O_F, sizeof tm.O_F_task_N);
}

}  // namespace

bool Controller::prepare(std::string &error)
{
    if (cfg.mode != CtrlMode::Door) return true;
    if (cfg.door.impedance_case != VI_CASE_CONST_LQR) {
        char err[512];
        if (vi_gmr_model_load(cfg.model.c_str(), &gmr, err, sizeof err) != VI_OK) {
            error = std::string("door.model: ") + err;
            return false;
        }
        if (gmr.input_dim != 3) {
            error = "door.model: " + cfg.model + " must take the 3-D TCP position as input";
            return false;
        }
    }
    if (vi_lqr_table_init(&lqr, VI_CONTROL_PERIOD_S, 1.0, 1e12, 1201) != VI_OK) {
        error = "the LQR gain table failed its checks";
        return false;
    }
    return true;
}

bool Controller::init(const double q[kDof], std::string &error)
{
    vi_impedance_params ip = cfg.impedance;
    std::memcpy(ip.q_ns_rad, q, sizeof ip.q_ns_rad);  // the nullspace posture: the start posture
    if (cfg.mode == CtrlMode::Door) {
        vi_door_mode_config c{};
        c.door = cfg.door;
        c.task = cfg.task;
        std::memcpy(c.K_c_N_m, cfg.K_c_N_m, sizeof c.K_c_N_m);
        c.tank_T0_J = cfg.tank_T0_J;
        c.impedance = ip;
        c.dt_s = VI_CONTROL_PERIOD_S;
        const char *why = "";
        if (vi_door_mode_init(&door, &c, &gmr, &lqr, q, &why) != VI_OK) {
            error = why;
            return false;
        }
    }
    if ((cfg.mode == CtrlMode::Hold || cfg.mode == CtrlMode::Guided) && !init_guided(q, ip, error)) return false;
    vi_output_chain_panda(&damping_chain_p, VI_CONTROL_PERIOD_S);
    vi_output_chain_init(&damping_chain);
    ready = true;
    return true;
}

bool Controller::init_guided(const double q[kDof], const vi_impedance_params &ip, std::string &error)
{
    guided_p = cfg.guided;
    guided_p.admittance.dt_s = guided_p.adaptive.dt_s = guided_p.ilc.dt_s = VI_CONTROL_PERIOD_S;
    diag6(cfg.K_trans_N_m, cfg.K_rot_Nm_rad, guided_p.K);
    diag6(cfg.D_trans_Ns_m, cfg.D_rot_Nms_rad, guided_p.D);
    for (int i = 0; i < 3; ++i) guided_p.law_axis[i] = i < 2 || cfg.law_axes == LawAxes::Xyz;
    // eq. 21's hold after T_i: the still spell that reveals the end of an iteration, in steps (and a movement shorter
    // than iteration_min_s before it, which the ILC takes back whole)
    guided_p.ilc.hold_steps =
        static_cast<size_t>(std::ceil((guided_p.iteration_still_s + guided_p.iteration_min_s) / VI_CONTROL_PERIOD_S)) +
        1;
    guided_p.impedance = ip;
    vi_output_chain_panda(&guided_p.chain, VI_CONTROL_PERIOD_S);
    if (vi_guided_init(&guided_s, &guided_p, q) != VI_OK) {
        error = "guided: bad parameters";
        return false;
    }
    return true;
}

void Controller::step(const double q[kDof], const double dq[kDof], const double O_f_h_N[3], uint32_t faults_in,
                      double tau_Nm[kDof], varimp_telemetry_t &tm)
{
    switch (cfg.mode) {
    case CtrlMode::Door: step_door(q, dq, faults_in, tau_Nm, tm); break;
    case CtrlMode::Hold:
    case CtrlMode::Guided: step_guided(q, dq, O_f_h_N, faults_in, tau_Nm, tm); break;
    case CtrlMode::Damping: step_damping(q, dq, faults_in, tau_Nm, tm); break;
    }
    for (int i = 0; i < 3; ++i) tm.O_F_human_N[i] = O_f_h_N[i];
    tm.mode = static_cast<int8_t>(cfg.mode);
    std::memcpy(tm.q_rad, q, sizeof tm.q_rad);
    std::memcpy(tm.dq_rad_s, dq, sizeof tm.dq_rad_s);
    std::memcpy(tm.tau_cmd_Nm, tau_Nm, sizeof tm.tau_cmd_Nm);
}

void Controller::step_door(const double q[kDof], const double dq[kDof], uint32_t faults_in, double tau_Nm[kDof],
                           varimp_telemetry_t &tm)
{
    vi_door_mode_step(&door, q, dq, faults_in);
    const vi_door_output &out = door.out;
    std::memcpy(tau_Nm, out.tau_Nm, kDof * sizeof *tau_Nm);
    gains_copy(out.K, out.D, tm);
    pose_copy(out.impedance, door.task.O_p_d_m, door.task.O_R_d, tm);
    tm.gmr_frozen = static_cast<int8_t>(door.task.gmr_frozen ? 1 : 0);
    tm.tank_energy_J = door.door_s.tank.T_J;
    tm.state = static_cast<int8_t>(door.task_s.phase);
    tm.fault_bits = static_cast<int32_t>(out.faults);
    tm.status_bits = static_cast<int32_t>(out.status);
}

void Controller::step_guided(const double q[kDof], const double dq[kDof], const double O_f_h_N[3], uint32_t faults_in,
                             double tau_Nm[kDof], varimp_telemetry_t &tm)
{
    vi_guided_step_input in;
    std::memcpy(in.q_rad, q, sizeof in.q_rad);
    std::memcpy(in.dq_rad_s, dq, sizeof in.dq_rad_s);
    std::memcpy(in.O_f_h_N, O_f_h_N, sizeof in.O_f_h_N);
    in.follow = cfg.mode == CtrlMode::Guided;
    in.faults_in = faults_in;
    static vi_guided_step_output out;
    vi_guided_step(&guided_s, &guided_p, &in, &out);
    std::memcpy(tau_Nm, out.tau_Nm, kDof * sizeof *tau_Nm);
    gains_copy(out.K, out.D, tm);
    pose_copy(out.impedance, guided_s.O_p_r_m, guided_s.O_R_r, tm);
    tm.fault_bits = static_cast<int32_t>(out.faults);
    tm.status_bits = static_cast<int32_t>(out.status);
    tm.law = static_cast<int8_t>(guided_p.law);
    tm.iteration = static_cast<int32_t>(out.iteration);
    std::memcpy(tm.O_u_N, out.O_u_N, sizeof tm.O_u_N);
    std::memcpy(tm.O_d_hat_N, out.O_d_hat_N, sizeof tm.O_d_hat_N);
}

void Controller::step_damping(const double q[kDof], const double dq[kDof], uint32_t faults_in, double tau_Nm[kDof],
                              varimp_telemetry_t &tm)
{
    double raw[kDof], R[9];
    for (int i = 0; i < kDof; ++i)
        raw[i] = cfg.offset_Nm[i] - (i < 4 ? cfg.damping_Nms_rad : cfg.damping_Nms_rad / 5.0) * dq[i];
    vi_output_chain_step(&damping_chain, &damping_chain_p, raw, faults_in, tau_Nm);
    vi_panda_fk(q, VI_PANDA_TCP, tm.O_p_EE_m, R);
    quat(R, tm.O_quat_EE);
    std::memcpy(tm.O_p_EE_d_m, tm.O_p_EE_m, sizeof tm.O_p_EE_d_m);
    quat(R, tm.O_quat_EE_d);
    tm.fault_bits = static_cast<int32_t>(damping_chain.faults);
}

vi_ctrl_mode Controller::as_mode()
{
    const auto init_mode = [](void *self, const double *q) {
        Controller &c = *static_cast<Controller *>(self);
        return c.init(q, c.init_error) ? 0 : 1;
    };
    const auto step_mode = [](void *self, const double *q, const double *dq, const double *O_f_h_N, uint32_t faults,
                              double *tau_Nm, varimp_telemetry_t *tm) {
        static_cast<Controller *>(self)->step(q, dq, O_f_h_N, faults, tau_Nm, *tm);
    };
    return vi_ctrl_mode{this, init_mode, step_mode};
}

}  // namespace varimp
