// varimp_ctrl: the fixed-step 1 kHz controller process. Every JointState k from the plant is answered by
// one TorqueCommand (StateStep = k) computed by the configured mode's pure step function; CtrlStatus
// goes out every 10 steps and telemetry (varimp_telemetry_t) on LCM every step. In lock-step the plant
// waits for each answer; in real time the controller counts deadline misses (state in to command out
// slower than controller.deadline_us). Everything is allocated before the first state; the loop
// encodes telemetry into a fixed buffer.
#include <getopt.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include <Eigen/Dense>
#include <lcm/lcm.h>

#include "app/ctrl_config.hpp"
#include "varimp_telemetry_t.h"

extern "C" {
#include "app/control_step.h"
#include "app/door_task.h"
#include "app/guided_step.h"
#include "common/vi_args.h"
#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "common/vi_realtime.h"
#include "io/can_link.h"
#include "laws/gmr_model.h"
#include "protocol/frame_codec.h"
#include "protocol/signal_map.h"
#include "robot/panda_kinematics.h"
#include "robot/panda_limits.h"
}

namespace {

using varimp::CtrlConfig;
using varimp::CtrlMode;

volatile sig_atomic_t running = 1;
void on_signal(int) { running = 0; }
constexpr int kDof = 7;

void usage(FILE *out)
{
    std::fprintf(out,
                 "usage: varimp_ctrl --can URI [--config FILE.toml] [--lockstep] [--steps N] [--duration-s S]\n"
                 "                   [--idle-exit-s S] [--no-lcm] [--damping NMS_RAD] [--offset J:NM ...]\n"
                 "       varimp_ctrl --config FILE --check      varimp_ctrl --config-help\n"
                 "  --can URI           CAN link: %s\n"
                 "  --config FILE       controller configuration (TOML; default: mode = hold, defaults below)\n"
                 "  --check             with --config: validate it, print it resolved, exit\n"
                 "  --config-help       every key with its default, range and unit\n"
                 "  --lockstep          the plant waits for every command (no deadline counting)\n"
                 "  --steps N           stop after answering N distinct joint states\n"
                 "  --duration-s S      stop after S seconds of wall time\n"
                 "  --idle-exit-s S     stop when no joint state came for S seconds after the first\n"
                 "  --no-lcm            no telemetry (default: varimp_telemetry_t on VARIMP_TELEMETRY every step, to\n"
                 "                      LCM_DEFAULT_URL, LCM's default udpm://239.255.76.67:7667?ttl=0 when unset)\n"
                 "  --rt PRIO           real-time: lock memory (mlockall) and run SCHED_FIFO at PRIO (1..99; needs root\n"
                 "                      or CAP_SYS_NICE); refused settings are an error\n"
                 "  --damping B, --offset J:NM   diagnostic mode damping: tau = offset - B dq (joints 5-7: B/5)\n"
                 "Prints a JSON summary at the end.\n",
                 vi_can_uri_help());
}

double now_s()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Frames {
    const vi_dbc_message *js, *tc, *cs, *ft;
    int q[kDof], qd[kDof], tau[kDof], wrench[3];
    int js_step, js_mode, tc_step, tc_mode, cs_state, cs_mode, cs_faults, cs_overruns, cs_tank, cs_step_time;
};

bool map_frames(Frames &f)
{
    f.js = vi_dbc_find_name("JointState");
    f.tc = vi_dbc_find_name("TorqueCommand");
    f.cs = vi_dbc_find_name("CtrlStatus");
    f.ft = vi_dbc_find_name("FtWrench");
    if (!f.js || !f.tc || !f.cs || !f.ft || vi_signal_series(f.js, "Q", kDof, f.q) || vi_signal_series(f.js, "Qd", kDof, f.qd) ||
        vi_signal_series(f.tc, "Tau", kDof, f.tau))
        return false;
    static const char *names[3] = {"Fx", "Fy", "Fz"};
    for (int i = 0; i < 3; ++i) f.wrench[i] = vi_dbc_signal_index(f.ft, names[i]);
    f.js_step = vi_dbc_signal_index(f.js, "Step");
    f.js_mode = vi_dbc_signal_index(f.js, "PlantMode");
    f.tc_step = vi_dbc_signal_index(f.tc, "StateStep");
    f.tc_mode = vi_dbc_signal_index(f.tc, "CmdMode");
    f.cs_state = vi_dbc_signal_index(f.cs, "State");
    f.cs_mode = vi_dbc_signal_index(f.cs, "Mode");
    f.cs_faults = vi_dbc_signal_index(f.cs, "Faults");
    f.cs_overruns = vi_dbc_signal_index(f.cs, "Overruns");
    f.cs_tank = vi_dbc_signal_index(f.cs, "TankEnergy");
    f.cs_step_time = vi_dbc_signal_index(f.cs, "StepTime");
    return f.wrench[0] >= 0 && f.wrench[1] >= 0 && f.wrench[2] >= 0 && f.js_mode >= 0;
}

void quat(const double R[9], double q[4])
{
    const Eigen::Matrix3d M = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R);
    const Eigen::Quaterniond e(M);
    q[0] = e.w(); q[1] = e.x(); q[2] = e.y(); q[3] = e.z();
}

void diag6(double kt, double kr, double out[36])
{
    std::memset(out, 0, 36 * sizeof *out);
    for (int i = 0; i < 3; ++i) { out[7 * i] = kt; out[7 * (i + 3)] = kr; }
}

// Everything the modes need, set up at the first joint state.
struct Controller {
    CtrlConfig cfg;
    vi_gmr_model gmr{};
    vi_lqr_table lqr{};
    vi_door_params door_p{};
    vi_door_state door_s{};
    vi_door_task_params task_p{};
    vi_door_task_state task_s{};
    vi_guided_params guided_p{};
    vi_guided_state guided_s{};
    vi_output_chain_params damping_chain_p{};  // the diagnostic mode passes the same output chain
    vi_output_chain_state damping_chain{};
    bool ready = false;

    // Model file and gain table, before the bus opens (a bad model stops the start, not the first step).
    bool prepare(std::string &error)
    {
        if (cfg.mode != CtrlMode::Door) return true;
        if (cfg.impedance_case != 3) {
            char err[512];
            if (vi_gmr_model_load(cfg.model.c_str(), &gmr, err, sizeof err) != VI_OK) {
                error = std::string("door.model: ") + err;
                return false;
            }
            if (gmr.input_dim != 3) { error = "door.model: " + cfg.model + " must take the 3-D TCP position as input"; return false; }
        }
        if (vi_lqr_table_init(&lqr, 1e-3, 1.0, 1e12, 1201) != VI_OK) { error = "the LQR gain table failed its checks"; return false; }
        return true;
    }

    // The rest, at the first joint state: everything that depends on the start posture.
    bool init(const double q[kDof], std::string &error)
    {
        vi_impedance_params ip{};
        ip.k_ns_Nm_rad = cfg.k_ns_Nm_rad;
        ip.d_ns_Nms_rad = cfg.d_ns_Nms_rad;
        ip.pinv_damping = cfg.pinv_damping;
        std::memcpy(ip.q_ns_rad, q, sizeof ip.q_ns_rad);
        double p[3], R[9];
        vi_panda_fk(q, VI_PANDA_TCP, p, R);
        if (cfg.mode == CtrlMode::Door) {
            door_p.impedance_case = static_cast<vi_impedance_case>(cfg.impedance_case);
            door_p.r = cfg.r;
            door_p.scale = cfg.scale;
            door_p.zeta = cfg.zeta;
            std::memcpy(door_p.Q_const, cfg.case3_cds, sizeof door_p.Q_const);
            for (int i = 0; i < 3; ++i) door_p.q_rot[i] = cfg.q_rot[i];
            double K3[9], D3[9];
            if (cfg.impedance_case == 3 && vi_lqr_gains(&lqr, door_p.Q_const, cfg.r, K3, D3) != VI_OK) {
                error = "door.case3_cds must be positive definite with eigenvalues / r inside the gain table";
                return false;
            }
            door_p.gmr_desired = cfg.gmr_input == varimp::GmrInput::Desired;
            // the constant part: K_c translational, and the (constant) rotational LQR stiffness
            for (int i = 0; i < 3; ++i) {
                double k, d;
                if (vi_lqr_table_gains(&lqr, cfg.q_rot[i] / cfg.r, &k, &d) != VI_OK) { error = "door.q_rot / door.r outside the gain table"; return false; }
                for (int j = 0; j < 3; ++j) door_p.K_c[6 * i + j] = cfg.K_c_N_m[3 * i + j];
                door_p.K_c[7 * (i + 3)] = k;
            }
            door_p.impedance = ip;
            door_p.tank = {cfg.tank_T_low_J, cfg.tank_T_high_J, 1e-3};
            vi_output_chain_panda(&door_p.chain, 1e-3);
            door_s.gmr = &gmr;
            door_s.lqr = &lqr;
            if (vi_tank_init(&door_s.tank, &door_p.tank, cfg.tank_T0_J) != VI_OK) { error = "door.tank_*: bad tank levels"; return false; }
            vi_output_chain_init(&door_s.chain);
            task_p = {{cfg.hinge_m[0], cfg.hinge_m[1]}, cfg.handle_z_m, cfg.radius_m, cfg.target_rad, cfg.open_s,
                      cfg.max_error_m, cfg.still_speed_m_s, cfg.reach_m, cfg.settle_s, cfg.grasp_s, cfg.release_s,
                      cfg.approach_speed_m_s, 1e-3, cfg.hinge == varimp::DoorHinge::Estimate ? 1 : 0,
                      cfg.estimate_arc_m, cfg.estimate_tau_s, cfg.max_hinge_shift_m};
            if (vi_door_task_init(&task_s, &task_p, p, R) != VI_OK) { error = "door: bad task parameters"; return false; }
        } else if (cfg.mode == CtrlMode::Hold || cfg.mode == CtrlMode::Guided) {
            guided_p.admittance = {{cfg.M_kg, cfg.M_kg, cfg.M_kg}, {cfg.B_Ns_m, cfg.B_Ns_m, cfg.B_Ns_m}, 1e-3};
            diag6(cfg.K_trans_N_m, cfg.K_rot_Nm_rad, guided_p.K);
            diag6(cfg.D_trans_Ns_m, cfg.D_rot_Nms_rad, guided_p.D);
            guided_p.wrench_bound_N = cfg.wrench_bound_N;
            guided_p.base = static_cast<vi_guided_base>(cfg.base);
            guided_p.inertia = static_cast<vi_guided_inertia>(cfg.inertia);
            for (int i = 0; i < 3; ++i) guided_p.law_axis[i] = i < 2 || cfg.law_axes == varimp::LawAxes::Xyz;
            guided_p.law = static_cast<vi_guided_law>(cfg.law);
            guided_p.D_transparent_Ns_m = cfg.D_transparent_Ns_m;
            guided_p.iteration_speed_m_s = cfg.iteration_speed_m_s;
            guided_p.iteration_still_s = cfg.iteration_still_s;
            for (int i = 0; i < 3; ++i) {
                guided_p.velocity.a[i] = cfg.vel_a;
                guided_p.velocity.b[i] = cfg.vel_b;
                guided_p.velocity.c[i] = cfg.vel_c;
                guided_p.adaptive.A_f[i] = cfg.ad_A_f;
                guided_p.adaptive.A_d[i] = cfg.ad_A_d;
                guided_p.adaptive.A_c[i] = cfg.ad_A_c;
                guided_p.adaptive.K_e[i] = cfg.ad_K_e;
                guided_p.ilc.A[i] = cfg.ilc_A;
                guided_p.ilc.A_v[i] = cfg.ilc_A_v;
                guided_p.ilc.A_p[i] = cfg.ilc_A_p;
                guided_p.ilc.K_e[i] = cfg.ilc_K_e;
            }
            guided_p.adaptive.dt_s = 1e-3;
            guided_p.ilc.eta_m_s = cfg.ilc_eta;
            guided_p.ilc.mu_m_s = cfg.ilc_mu;
            guided_p.ilc.T_bar_s = cfg.ilc_T_bar_s;
            guided_p.ilc.dt_s = 1e-3;
            guided_p.ilc.path_step_m = cfg.ilc_path_step_m;
            guided_p.ilc.path_max_m = cfg.ilc_path_max_m;
            guided_p.ilc.hold_steps = static_cast<size_t>(std::ceil(cfg.iteration_still_s / 1e-3)) + 1;
            guided_p.impedance = ip;
            vi_output_chain_panda(&guided_p.chain, 1e-3);
            if (vi_guided_init(&guided_s, &guided_p, q) != VI_OK) { error = "guided: bad parameters"; return false; }
        }
        vi_output_chain_panda(&damping_chain_p, 1e-3);
        vi_output_chain_init(&damping_chain);
        ready = true;
        return true;
    }

    // One step: torques and telemetry from the joint state and the latest human force.
    void step(const double q[kDof], const double dq[kDof], const double f_h[3], uint32_t faults_in, double tau[kDof],
              varimp_telemetry_t &tm)
    {
        double p_d[3] = {0, 0, 0}, R_d[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        const vi_impedance_output *imp = nullptr;
        switch (cfg.mode) {
        case CtrlMode::Door: {
            double p[3], R[9], J[42], v[3] = {0, 0, 0};
            vi_panda_fk_jacobian(q, VI_PANDA_TCP, p, R, J);
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < kDof; ++j) v[i] += J[7 * i + j] * dq[j];
            vi_door_task_output task;
            vi_door_task_step(&task_s, &task_p, p, v, &task);
            vi_door_input in;
            std::memcpy(in.q_rad, q, sizeof in.q_rad);
            std::memcpy(in.dq_rad_s, dq, sizeof in.dq_rad_s);
            std::memcpy(in.O_p_d_m, task.O_p_d_m, sizeof in.O_p_d_m);
            std::memcpy(in.O_R_d, task.O_R_d, sizeof in.O_R_d);
            std::memcpy(in.O_v_d, task.O_v_d, sizeof in.O_v_d);
            in.gmr_frozen = task.gmr_frozen;
            tm.gmr_frozen = static_cast<int8_t>(task.gmr_frozen ? 1 : 0);
            in.faults_in = faults_in;
            static vi_door_output out;  // large: kept out of the stack frame
            vi_door_step(&door_s, &door_p, &in, &out);
            std::memcpy(tau, out.tau_Nm, kDof * sizeof *tau);
            std::memcpy(p_d, task.O_p_d_m, sizeof p_d);
            std::memcpy(R_d, task.O_R_d, sizeof R_d);
            gains_copy(out.K, out.D, tm);
            tm.tank_energy_J = door_s.tank.T_J;
            tm.state = static_cast<int8_t>(task_s.phase);
            tm.fault_bits = static_cast<int32_t>(out.faults);
            imp_copy(out.impedance, tm);
            imp = nullptr;
            break;
        }
        case CtrlMode::Hold:
        case CtrlMode::Guided: {
            vi_guided_step_input in;
            std::memcpy(in.q_rad, q, sizeof in.q_rad);
            std::memcpy(in.dq_rad_s, dq, sizeof in.dq_rad_s);
            std::memcpy(in.O_f_h_N, f_h, sizeof in.O_f_h_N);
            in.follow = cfg.mode == CtrlMode::Guided;
            in.faults_in = faults_in;
            static vi_guided_step_output out;
            vi_guided_step(&guided_s, &guided_p, &in, &out);
            std::memcpy(tau, out.tau_Nm, kDof * sizeof *tau);
            std::memcpy(p_d, guided_s.O_p_r_m, sizeof p_d);
            std::memcpy(R_d, guided_s.O_R_r, sizeof R_d);
            gains_copy(out.K, out.D, tm);
            tm.fault_bits = static_cast<int32_t>(out.faults);
            tm.law = static_cast<int8_t>(cfg.law);
            tm.iteration = static_cast<int32_t>(out.iteration);
            std::memcpy(tm.O_u_N, out.O_u_N, sizeof tm.O_u_N);
            std::memcpy(tm.O_d_hat_N, out.O_d_hat_N, sizeof tm.O_d_hat_N);
            imp = &out.impedance;
            break;
        }
        case CtrlMode::Damping:
        {
            double raw[kDof];
            for (int i = 0; i < kDof; ++i) raw[i] = cfg.offset_Nm[i] - (i < 4 ? cfg.damping_Nms_rad : cfg.damping_Nms_rad / 5.0) * dq[i];
            vi_output_chain_step(&damping_chain, &damping_chain_p, raw, faults_in, tau);
            vi_panda_fk(q, VI_PANDA_TCP, tm.O_p_EE_m, R_d);
            quat(R_d, tm.O_quat_EE);
            std::memcpy(p_d, tm.O_p_EE_m, sizeof p_d);
            tm.fault_bits = static_cast<int32_t>(damping_chain.faults);
            break;
        }
        }
        if (imp) imp_copy(*imp, tm);
        std::memcpy(tm.O_p_EE_d_m, p_d, sizeof p_d);
        quat(R_d, tm.O_quat_EE_d);
        for (int i = 0; i < 3; ++i) tm.O_F_human_N[i] = f_h[i];
        tm.mode = static_cast<int8_t>(cfg.mode);
        std::memcpy(tm.q_rad, q, sizeof tm.q_rad);
        std::memcpy(tm.dq_rad_s, dq, sizeof tm.dq_rad_s);
        std::memcpy(tm.tau_cmd_Nm, tau, sizeof tm.tau_cmd_Nm);
    }

    // the 6x6 impedance as telemetry's translational and rotational 3x3 blocks
    static void gains_copy(const double K[36], const double D[36], varimp_telemetry_t &tm)
    {
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                tm.K_trans_N_m[3 * i + j] = K[6 * i + j];
                tm.K_rot_Nm_rad[3 * i + j] = K[6 * (i + 3) + j + 3];
                tm.D_trans_Ns_m[3 * i + j] = D[6 * i + j];
                tm.D_rot_Nms_rad[3 * i + j] = D[6 * (i + 3) + j + 3];
            }
    }

    static void imp_copy(const vi_impedance_output &imp, varimp_telemetry_t &tm)
    {
        std::memcpy(tm.O_p_EE_m, imp.O_p_m, sizeof tm.O_p_EE_m);
        quat(imp.O_R, tm.O_quat_EE);
        for (int i = 0; i < 3; ++i) {
            tm.e_pos_m[i] = -imp.e[i];  // telemetry: p - p_d
            tm.e_rot_rad[i] = imp.e[3 + i];
        }
    }
};

}  // namespace

int main(int argc, char **argv)
{
    static const option options[] = {{"can", required_argument, nullptr, 'c'},
                                     {"config", required_argument, nullptr, 'f'},
                                     {"check", no_argument, nullptr, 'k'},
                                     {"config-help", no_argument, nullptr, 'H'},
                                     {"lockstep", no_argument, nullptr, 'l'},
                                     {"steps", required_argument, nullptr, 'n'},
                                     {"duration-s", required_argument, nullptr, 'd'},
                                     {"idle-exit-s", required_argument, nullptr, 'i'},
                                     {"no-lcm", no_argument, nullptr, 'L'},
                                     {"rt", required_argument, nullptr, 'R'},
                                     {"damping", required_argument, nullptr, 'b'},
                                     {"offset", required_argument, nullptr, 'o'},
                                     {"help", no_argument, nullptr, 'h'},
                                     {nullptr, 0, nullptr, 0}};
    const char *uri = nullptr, *config_path = nullptr;
    bool check_only = false, lockstep = false, use_lcm = true, damping_flags = false;
    double duration_s = -1.0, idle_exit_s = -1.0, damping = 5.0, offset[kDof] = {0};
    long max_steps = -1, rt_prio = 0;
    int c;
    while ((c = getopt_long(argc, argv, "h", options, nullptr)) != -1) {
        switch (c) {
        case 'c': uri = optarg; break;
        case 'f': config_path = optarg; break;
        case 'k': check_only = true; break;
        case 'H': std::fputs(varimp::ctrl_config_help().c_str(), stdout); return 0;
        case 'l': lockstep = true; break;
        case 'n': if (vi_parse_long("varimp_ctrl", "--steps", optarg, 1, 1000000000L, &max_steps)) return 2; break;
        case 'd': if (vi_parse_double("varimp_ctrl", "--duration-s", optarg, 1e-3, 1e6, &duration_s)) return 2; break;
        case 'i': if (vi_parse_double("varimp_ctrl", "--idle-exit-s", optarg, 1e-3, 1e6, &idle_exit_s)) return 2; break;
        case 'L': use_lcm = false; break;
        case 'R': if (vi_parse_long("varimp_ctrl", "--rt", optarg, 1, 99, &rt_prio)) return 2; break;
        case 'b': if (vi_parse_double("varimp_ctrl", "--damping", optarg, 0.0, 100.0, &damping)) return 2; damping_flags = true; break;
        case 'o': {
            char *colon = std::strchr(optarg, ':');
            long joint;
            double nm;
            if (!colon) { std::fprintf(stderr, "varimp_ctrl: --offset must be JOINT:NM, e.g. 1:2.5, got '%s'\n", optarg); return 2; }
            *colon = '\0';
            if (vi_parse_long("varimp_ctrl", "--offset joint", optarg, 1, kDof, &joint) ||
                vi_parse_double("varimp_ctrl", "--offset torque", colon + 1, -87.0, 87.0, &nm))
                return 2;
            offset[joint - 1] = nm;
            damping_flags = true;
            break;
        }
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    static Controller ctl;
    std::string error;
    if (config_path && !varimp::load_ctrl_config(config_path, ctl.cfg, error)) {
        std::fprintf(stderr, "varimp_ctrl: %s\n", error.c_str());
        return 1;
    }
    if (check_only) {
        if (!config_path) { std::fprintf(stderr, "varimp_ctrl: --check needs --config FILE\n"); return 2; }
        std::fputs(varimp::ctrl_config_toml(ctl.cfg).c_str(), stdout);
        return 0;
    }
    if (damping_flags) {
        if (config_path && ctl.cfg.mode != CtrlMode::Damping) {
            std::fprintf(stderr, "varimp_ctrl: --damping/--offset select the diagnostic mode; %s sets controller.mode = \"%s\"\n",
                         config_path, varimp::ctrl_mode_name(ctl.cfg.mode));
            return 2;
        }
        ctl.cfg.mode = CtrlMode::Damping;
        ctl.cfg.damping_Nms_rad = damping;
        std::memcpy(ctl.cfg.offset_Nm, offset, sizeof offset);
    }
    if (!uri || optind != argc) { usage(stderr); return 2; }
    if (!ctl.prepare(error)) {
        std::fprintf(stderr, "varimp_ctrl: %s\n", error.c_str());
        return 1;
    }
    Frames f{};
    if (!map_frames(f)) { std::fprintf(stderr, "varimp_ctrl: the DBC lacks JointState/TorqueCommand/CtrlStatus/FtWrench signals\n"); return 1; }
    lcm_t *lcm = nullptr;
    if (use_lcm && !(lcm = lcm_create(nullptr))) {
        const char *url = std::getenv("LCM_DEFAULT_URL");
        std::fprintf(stderr, "varimp_ctrl: cannot open LCM at %s (udpm needs a multicast route; --no-lcm runs without telemetry)\n",
                     url ? url : "LCM's default URL");
        return 1;
    }
    if (rt_prio > 0 && vi_realtime_enter("varimp_ctrl", rt_prio) != 0) {
        if (lcm) lcm_destroy(lcm);
        return 1;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    vi_can_link link;
    int rc = vi_can_open(&link, uri);
    if (rc != VI_OK) {
        std::fprintf(stderr, "varimp_ctrl: cannot open --can %s: %s%s\n", uri, rc == VI_E_SYS ? "" : "unknown URI form, expected ",
                     rc == VI_E_SYS ? std::strerror(errno) : vi_can_uri_help());
        if (lcm) lcm_destroy(lcm);
        return rc == VI_E_ARG ? 2 : 1;
    }
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    static uint8_t tm_buf[8192];
    uint8_t tc_counter = 0, cs_counter = 0;
    long answered = 0, overruns = 0, seq = 0;
    double last_step = -1.0, worst_us = 0.0, f_h[3] = {0, 0, 0}, f_h_until = -1.0;
    uint32_t faults = 0;
    // period of the joint states (real time: the plant's 1 kHz clock as the controller sees it)
    double period_sum = 0.0, period_sq = 0.0, period_max = 0.0;
    long periods = 0, late = 0;
    const double t0 = now_s();
    double last_state_s = -1.0, last_status_s = -1.0;
    long invalid_run = 0;        // JointState-ID frames refused since the last accepted state
    long implausible = 0;        // CRC-valid states refused by the joint-limit check
    long miss_run = 0;           // steps in a row slower than deadline_us
    uint32_t last_reported = 0;  // the controller's latched faults as last sent in CtrlStatus
    int status = 0;
    // CtrlStatus: the controller's heartbeat and fault report (every 10 ms in real time, also while the plant is
    // silent; every 10 answered states in lock-step, where wall time means nothing)
    double window_us = 0.0;      // the longest step since the last CtrlStatus (what StepTime reports)
    auto send_status = [&](const varimp_telemetry_t *tm) {
        double st[VI_DBC_MAX_SIGNALS] = {0};
        const uint32_t fb = tm ? static_cast<uint32_t>(tm->fault_bits) : (last_reported | faults);
        st[f.cs_state] = tm ? tm->state : 0;
        st[f.cs_mode] = static_cast<double>(ctl.cfg.mode);
        st[f.cs_faults] = static_cast<double>(fb);
        st[f.cs_overruns] = overruns > 65535 ? 65535.0 : static_cast<double>(overruns);
        const double tank_J = tm ? tm->tank_energy_J : 0.0;
        st[f.cs_tank] = tank_J < 65.535 ? tank_J : 65.535;
        st[f.cs_step_time] = window_us < 65535 ? window_us : 65535;
        window_us = 0.0;
        vi_can_frame sf;
        int r = vi_frame_pack(f.cs, st, cs_counter++, &sf);
        if (r == VI_OK) r = vi_can_send(&link, &sf);
        last_status_s = now_s();
        return r;
    };
    // in lock-step no state means no time passes for the plant either: only real time goes stale
    auto check_stale = [&](double t) {
        if (!lockstep && last_state_s > 0 && t - last_state_s > 1e-3 * ctl.cfg.stale_ms) faults |= VI_FAULT_STATE_STALE;
    };
    while (running && (max_steps < 0 || answered < max_steps) && (duration_s < 0 || now_s() - t0 < duration_s)) {
        vi_can_frame frame;
        const int got = vi_can_recv(&link, &frame, lockstep ? 2000 : 5);
        if (got < 0) { std::fprintf(stderr, "varimp_ctrl: receiving: %s (%s)\n", vi_strerror(got), std::strerror(errno)); status = 1; break; }
        if (got == 0) {
            check_stale(now_s());
            if (!lockstep && ctl.ready && now_s() - last_status_s >= 10e-3 && send_status(nullptr) != VI_OK) {
                std::fprintf(stderr, "varimp_ctrl: sending the heartbeat failed\n");
                status = 1;
                break;
            }
            if (idle_exit_s > 0 && last_state_s > 0 && now_s() - last_state_s > idle_exit_s) break;
            continue;
        }
        const double t_in = now_s();
        const vi_dbc_message *m;
        double v[VI_DBC_MAX_SIGNALS];
        if (vi_frame_accept(&rx, &frame, &m, v) != VI_OK) {
            // one refused state is a missed cycle; a run of them (libfranka stops after 20) latches the fault
            if (frame.id == f.js->id && ++invalid_run >= static_cast<long>(ctl.cfg.max_invalid_states))
                faults |= VI_FAULT_STATE_INVALID;
            continue;
        }
        if (m == f.ft) {
            for (int i = 0; i < 3; ++i) f_h[i] = v[f.wrench[i]];
            f_h_until = t_in + 1e-3 * ctl.cfg.wrench_timeout_ms;
            continue;
        }
        if (m != f.js) continue;
        double q[kDof], dq[kDof], tau[kDof];
        for (int i = 0; i < kDof; ++i) { q[i] = v[f.q[i]]; dq[i] = v[f.qd[i]]; }
        // a CRC-valid state the arm cannot be in (beyond its stops or twice its speed, or a clipped value)
        // is refused like a corrupted frame: a missed cycle, and a run of them latches STATE_INVALID
        if (vi_panda_state_check(q, dq, nullptr, nullptr) != VI_OK) {
            implausible++;
            if (++invalid_run >= static_cast<long>(ctl.cfg.max_invalid_states)) faults |= VI_FAULT_STATE_INVALID;
            continue;
        }
        invalid_run = 0;
        // the plant braked (its watchdog lost our commands, or an E-stop): whatever this controller's laws
        // integrated meanwhile is stale, so it stops too (safe ramp) and a restart is the reset
        if (static_cast<unsigned>(v[f.js_mode]) & 1u) faults |= VI_FAULT_PLANT_BRAKED;
        check_stale(t_in);
        if (last_state_s > 0) {
            const double T = t_in - last_state_s;
            period_sum += T;
            period_sq += T * T;
            period_max = T > period_max ? T : period_max;
            late += T > 1.5e-3;
            periods++;
        }
        last_state_s = t_in;
        if (!ctl.ready && !ctl.init(q, error)) {
            std::fprintf(stderr, "varimp_ctrl: %s\n", error.c_str());
            status = 1;
            break;
        }
        if (t_in > f_h_until) f_h[0] = f_h[1] = f_h[2] = 0.0;  // dead-man: no recent F/T frame
        static varimp_telemetry_t tm;
        std::memset(&tm, 0, sizeof tm);
        ctl.step(q, dq, f_h, faults, tau, tm);
        double out[VI_DBC_MAX_SIGNALS] = {0};
        for (int i = 0; i < kDof; ++i) out[f.tau[i]] = tau[i];
        out[f.tc_step] = v[f.js_step];
        out[f.tc_mode] = 1;
        vi_can_frame cmd;
        rc = vi_frame_pack(f.tc, out, tc_counter++, &cmd);
        if (rc == VI_OK) rc = vi_can_send(&link, &cmd);
        const double step_us = 1e6 * (now_s() - t_in);
        worst_us = step_us > worst_us ? step_us : worst_us;
        window_us = step_us > window_us ? step_us : window_us;
        if (!lockstep && step_us > ctl.cfg.deadline_us) {
            overruns++;
            // a run of late steps (libfranka stops after 20 missed cycles) latches the fault: safe command
            if (++miss_run >= static_cast<long>(ctl.cfg.max_deadline_misses)) faults |= VI_FAULT_DEADLINE;
        } else {
            miss_run = 0;
        }
        last_reported = static_cast<uint32_t>(tm.fault_bits);
        if (rc == VI_OK && (lockstep ? answered % 10 == 0 : now_s() - last_status_s >= 10e-3)) rc = send_status(&tm);
        if (rc != VI_OK) { std::fprintf(stderr, "varimp_ctrl: sending: %s\n", vi_strerror(rc)); status = 1; break; }
        if (lcm) {
            tm.utime_us = static_cast<int64_t>(1e6 * t_in);
            tm.seq = seq++;
            tm.plant_step = static_cast<int64_t>(v[f.js_step]);
            tm.step_time_us = static_cast<float>(step_us);
            tm.overruns = static_cast<int32_t>(overruns);
            tm.can_rx_rejects = static_cast<int32_t>(rx.stats.unknown_id + rx.stats.bad_length + rx.stats.bad_crc + rx.stats.bad_counter);
            const int n = varimp_telemetry_t_encode(tm_buf, 0, sizeof tm_buf, &tm);
            if (n < 0 || lcm_publish(lcm, "VARIMP_TELEMETRY", tm_buf, static_cast<unsigned>(n)) != 0) {
                std::fprintf(stderr, "varimp_ctrl: publishing telemetry on LCM failed\n");
                status = 1;
                break;
            }
        }
        if (v[f.js_step] != last_step) answered++;
        last_step = v[f.js_step];
    }
    vi_can_close(&link);
    if (lcm) lcm_destroy(lcm);
    const double mean = periods ? period_sum / static_cast<double>(periods) : 0.0;
    const double var = periods ? period_sq / static_cast<double>(periods) - mean * mean : 0.0;
    std::printf("{\"mode\": \"%s\", \"answered\": %ld, \"rejected\": %llu, \"overruns\": %ld, \"worst_step_us\": %.1f, "
                "\"state_period_mean_us\": %.2f, \"state_period_std_us\": %.2f, \"state_period_max_us\": %.1f, "
                "\"states_late_1p5ms\": %ld, \"wall_s\": %.3f, \"door_phase\": %d, \"tank_J\": %.4f, \"faults\": %u, "
                "\"implausible_states\": %ld}\n",
                varimp::ctrl_mode_name(ctl.cfg.mode), answered,
                static_cast<unsigned long long>(rx.stats.unknown_id + rx.stats.bad_length + rx.stats.bad_crc + rx.stats.bad_counter),
                overruns, worst_us, 1e6 * mean, 1e6 * std::sqrt(var > 0 ? var : 0.0), 1e6 * period_max, late, now_s() - t0,
                static_cast<int>(ctl.task_s.phase), ctl.door_s.tank.T_J, faults, implausible);
    return status;
}
