#include "plant_loop.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include <lcm/lcm.h>

#include "joint_friction.hpp"
#include "ode_arm.hpp"
#include "scene_world.hpp"
#include "varimp_ground_truth_t.h"
#include "varimp_human_force_t.h"

extern "C" {
#include "common/vi_error.h"
#include "protocol/signal_map.h"
}

namespace varimp {
namespace {

double now_s()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Frames {
    const vi_dbc_message *js, *tc, *ps, *es, *ft;
    int q[kMaxJoints], qd[kMaxJoints], tau_j[kMaxJoints], tau[kMaxJoints], wrench[6];
    int js_step, js_mode, tc_step, tc_mode, ps_state, ps_faults, ps_step, ps_age, es_active, ft_source;
    uint8_t js_counter = 0, ps_counter = 0, ft_counter = 0;
};

bool map_frames(Frames &f, int dof, std::string &error)
{
    f.js = vi_dbc_find_name("JointState");
    f.tc = vi_dbc_find_name("TorqueCommand");
    f.ps = vi_dbc_find_name("PlantStatus");
    f.es = vi_dbc_find_name("EmergencyStop");
    f.ft = vi_dbc_find_name("FtWrench");
    static const char *wrench_names[6] = {"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"};
    for (int i = 0; f.ft && i < 6; ++i) f.wrench[i] = vi_dbc_signal_index(f.ft, wrench_names[i]);
    if (!f.js || !f.tc || !f.ps || !f.es || !f.ft || vi_signal_series(f.js, "Q", dof, f.q) || vi_signal_series(f.js, "Qd", dof, f.qd) ||
        vi_signal_series(f.js, "TauJ", dof, f.tau_j) || vi_signal_series(f.tc, "Tau", dof, f.tau)) {
        error = "the DBC lacks the JointState/TorqueCommand/PlantStatus/EmergencyStop/FtWrench signals this plant needs";
        return false;
    }
    f.js_step = vi_dbc_signal_index(f.js, "Step");
    f.js_mode = vi_dbc_signal_index(f.js, "PlantMode");
    f.tc_step = vi_dbc_signal_index(f.tc, "StateStep");
    f.tc_mode = vi_dbc_signal_index(f.tc, "CmdMode");
    f.ps_state = vi_dbc_signal_index(f.ps, "State");
    f.ps_faults = vi_dbc_signal_index(f.ps, "Faults");
    f.ps_step = vi_dbc_signal_index(f.ps, "Step");
    f.ps_age = vi_dbc_signal_index(f.ps, "CmdAge");
    f.es_active = vi_dbc_signal_index(f.es, "Active");
    f.ft_source = vi_dbc_signal_index(f.ft, "Source");
    for (int i = 0; i < 6; ++i)
        if (f.wrench[i] < 0) { error = "the DBC's FtWrench lacks Fx..Tz"; return false; }
    return true;
}

// Values of a signal clipped into its DBC range, so that a state beyond it is still sent (saturated).
double clip(const vi_dbc_message *m, int i, double v)
{
    return std::fmin(std::fmax(v, m->signals[i].minimum), m->signals[i].maximum);
}

// TCP pose and twist from the joint frames of one kinematics pass: what the ground truth reports.
void tcp_state(const ArmModel &arm, const Eigen::Isometry3d *T, const Eigen::Isometry3d &tcp, const double *dq,
               varimp_ground_truth_t &gt)
{
    const Eigen::Vector3d p = tcp.translation();
    Eigen::Vector3d v, w;
    arm_tcp_twist(arm, T, p, dq, v, w);
    const Eigen::Quaterniond quat(tcp.linear());
    for (int i = 0; i < 3; ++i) {
        gt.O_p_TCP_m[i] = p[i];
        gt.O_v_TCP[i] = v[i];
        gt.O_v_TCP[3 + i] = w[i];
    }
    gt.O_quat_TCP[0] = quat.w();
    gt.O_quat_TCP[1] = quat.x();
    gt.O_quat_TCP[2] = quat.y();
    gt.O_quat_TCP[3] = quat.z();
}

// The latest human_force_t from LCM (human.source = "lcm"), checked before it is used.
struct LcmHuman {
    varimp_human_force_t msg{};
    bool fresh = false;
    long accepted = 0, rejected = 0;
    double max_force_N = 0.0, max_torque_Nm = 0.0, max_rate_hz = 0.0;
    double window_start_s = -1.0;  // the rate bound: messages counted per 1 s window
    long in_window = 0;
};

// A human wrench the plant applies: finite, |F| and |T| within the scene's bounds.
bool wrench_within(const double F[3], const double T[3], double max_force_N, double max_torque_Nm)
{
    double f2 = 0.0, t2 = 0.0;
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(F[i]) || !std::isfinite(T[i])) return false;
        f2 += F[i] * F[i];
        t2 += T[i] * T[i];
    }
    return f2 <= max_force_N * max_force_N && t2 <= max_torque_Nm * max_torque_Nm;
}

void on_human_force(const lcm_recv_buf_t *, const char *, const varimp_human_force_t *m, void *user)
{
    LcmHuman &h = *static_cast<LcmHuman *>(user);
    const double t = now_s();
    if (h.window_start_s < 0 || t - h.window_start_s >= 1.0) {
        h.window_start_s = t;
        h.in_window = 0;
    }
    const bool ok = static_cast<double>(++h.in_window) <= h.max_rate_hz && m->valid_for_ms > 0 && m->valid_for_ms <= 10000 &&
                    wrench_within(m->O_F_N, m->O_T_Nm, h.max_force_N, h.max_torque_Nm);
    if (!ok) { h.rejected++; return; }
    h.msg = *m;
    h.fresh = true;
    h.accepted++;
}

struct Lcm {
    lcm_t *lcm = nullptr;
    varimp_human_force_t_subscription_t *human = nullptr;  // owned: LCM frees it on unsubscribe only
    ~Lcm()
    {
        if (human) varimp_human_force_t_unsubscribe(lcm, human);
        if (lcm) lcm_destroy(lcm);
    }
};

}  // namespace

bool run_plant(const ArmModel &arm, const PlantConfig &cfg, vi_can_link &link, volatile sig_atomic_t *running,
               PlantReport &r, std::string &error)
{
    Frames f{};
    if (!map_frames(f, arm.dof, error)) return false;
    OdeArm sim;
    const Scene &scene = cfg.scene;
    if (!sim.init(arm, scene.q0_rad, cfg.dt_s, 9.81, error)) return false;
    SceneWorld world;
    {
        Eigen::Isometry3d T[kMaxJoints], tcp;
        arm_fk(arm, scene.q0_rad, T, tcp);
        if (!world.init(scene, sim, tcp.translation(), error)) return false;
    }
    const HumanSource source = scene.human.source;
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    r = PlantReport{};
    Lcm lcm;
    if (cfg.lcm_url && !(lcm.lcm = lcm_create(cfg.lcm_url))) {
        error = std::string("cannot open LCM at '") + cfg.lcm_url + "' (udpm needs a multicast route)";
        return false;
    }
    LcmHuman lcm_human;
    lcm_human.max_force_N = scene.human.max_force_N;
    lcm_human.max_torque_Nm = scene.human.max_torque_Nm;
    lcm_human.max_rate_hz = scene.human.max_rate_hz;
    if (source == HumanSource::Lcm) {
        if (!lcm.lcm) { error = "human.source = \"lcm\" needs an LCM URL (--lcm)"; return false; }
        lcm.human = varimp_human_force_t_subscribe(lcm.lcm, "VARIMP_HUMAN_FORCE", on_human_force, &lcm_human);
    }
    static uint8_t gt_buf[4096];  // ground truth encoded here: no allocation in the loop
    const long steps = std::lround(scene.duration_s / cfg.dt_s);
    const long watchdog_steps = std::max(1L, std::lround(cfg.watchdog_ms * 1e-3 / cfg.dt_s));
    double tau_cmd[kMaxJoints] = {0}, tau_applied[kMaxJoints] = {0};
    bool braking = false;
    bool started = false;  // the first valid command starts the watchdog; until then the arm is held
    long last_valid = 0;
    const double t_start = now_s();
    double next_tick = t_start;

    auto send = [&](const vi_dbc_message *m, const double *v, uint8_t &counter) {
        vi_can_frame frame;
        int rc = vi_frame_pack(m, v, counter++, &frame);
        if (rc == VI_OK) rc = vi_can_send(&link, &frame);
        if (rc != VI_OK) error = std::string("sending ") + m->name + ": " + vi_strerror(rc) + (rc == VI_E_SYS ? std::string(" (") + std::strerror(errno) + ")" : "");
        return rc == VI_OK;
    };

    for (long k = 0; k < steps && *running; ++k) {
        double q[kMaxJoints], dq[kMaxJoints], v[VI_DBC_MAX_SIGNALS] = {0};
        const double t = static_cast<double>(k) * cfg.dt_s;
        sim.state(q, dq);
        varimp_ground_truth_t gt{};
        Eigen::Isometry3d T_joint[kMaxJoints], T_tcp;
        arm_fk(arm, q, T_joint, T_tcp);
        tcp_state(arm, T_joint, T_tcp, dq, gt);
        const Eigen::Vector3d p_tcp(gt.O_p_TCP_m), v_tcp(gt.O_v_TCP);
        if (lcm_human.fresh) {  // an LCM message read last step holds for its own validity time
            lcm_human.fresh = false;
            Eigen::Matrix<double, 6, 1> w;
            w << lcm_human.msg.O_F_N[0], lcm_human.msg.O_F_N[1], lcm_human.msg.O_F_N[2], lcm_human.msg.O_T_Nm[0],
                lcm_human.msg.O_T_Nm[1], lcm_human.msg.O_T_Nm[2];
            world.set_external_human(w, now_s() + 1e-3 * lcm_human.msg.valid_for_ms);
        }
        const SceneWrenches wr = world.evaluate(t, p_tcp, v_tcp, now_s());
        for (int i = 0; i < arm.dof; ++i) {
            v[f.q[i]] = clip(f.js, f.q[i], q[i]);
            v[f.qd[i]] = clip(f.js, f.qd[i], dq[i]);
            v[f.tau_j[i]] = clip(f.js, f.tau_j[i], tau_applied[i]);
        }
        v[f.js_step] = static_cast<double>(k);
        v[f.js_mode] = (braking ? 1 : 0) | (scene.gravity_compensation ? 2 : 0) | (cfg.lockstep ? 4 : 0);
        if (!send(f.js, v, f.js_counter)) return false;
        if (source != HumanSource::Can) {  // the F/T sensor: what the human applies this step
            double w[VI_DBC_MAX_SIGNALS] = {0};
            w[f.ft_source] = source == HumanSource::Lcm ? 2 : 0;
            for (int i = 0; i < 6; ++i) w[f.wrench[i]] = clip(f.ft, f.wrench[i], wr.human[i]);
            if (!send(f.ft, w, f.ft_counter)) return false;
        }
        if (k % 10 == 0) {
            double s[VI_DBC_MAX_SIGNALS] = {0};
            s[f.ps_state] = braking ? 2 : 1;
            s[f.ps_faults] = r.faults;
            s[f.ps_step] = static_cast<double>(k);
            s[f.ps_age] = std::fmin(65535.0, static_cast<double>(k - last_valid) * cfg.dt_s * 1e3);
            if (!send(f.ps, s, f.ps_counter)) return false;
        }

        // receive: in lock-step until the command for k (unless braking), in real time until the next tick;
        // in lock-step the first state is repeated until a controller answers it (startup_wait_s)
        bool got = false;
        const double t_step = now_s();
        const double wait_until = !cfg.lockstep ? (next_tick += cfg.dt_s)
                                  : !started    ? t_step + cfg.startup_wait_s
                                                : t_step + (braking ? 0.0 : cfg.lockstep_wait_ms * 1e-3);
        double next_repeat = t_step + 0.1;
        for (;;) {
            if (cfg.lockstep && !started && now_s() >= next_repeat) {
                if (!send(f.js, v, f.js_counter)) return false;
                next_repeat += 0.1;
            }
            const double left = wait_until - now_s();
            if ((cfg.lockstep && got) || (left <= 0 && !cfg.lockstep)) break;
            vi_can_frame frame;
            const double slice = (cfg.lockstep && !started) ? std::fmin(left, next_repeat - now_s()) : left;
            const int n = vi_can_recv(&link, &frame, slice > 0 ? static_cast<int64_t>(slice * 1e6) : 0);
            if (n < 0) {
                error = std::string("receiving: ") + vi_strerror(n) + " (" + std::strerror(errno) + ")";
                return false;
            }
            if (n == 0) {
                if (now_s() >= wait_until || !*running) break;
                continue;
            }
            const vi_dbc_message *m;
            double in[VI_DBC_MAX_SIGNALS];
            if (vi_frame_accept(&rx, &frame, &m, in) != VI_OK) continue;
            if (m == f.ft) {
                if (source == HumanSource::Can) {
                    double F[3], T[3];
                    for (int i = 0; i < 3; ++i) { F[i] = in[f.wrench[i]]; T[i] = in[f.wrench[3 + i]]; }
                    if (!wrench_within(F, T, scene.human.max_force_N, scene.human.max_torque_Nm)) {
                        r.human_rejected++;
                        continue;
                    }
                    Eigen::Matrix<double, 6, 1> w;
                    w << F[0], F[1], F[2], T[0], T[1], T[2];
                    world.set_external_human(w, now_s() + 1e-3 * scene.human.can_timeout_ms);
                    r.human_msgs++;
                }
            } else if (m == f.es) {
                if (in[f.es_active] >= 0.5) {
                    r.faults |= kPlantFaultEstop;
                    if (!braking) r.brake_step = r.brake_step < 0 ? k : r.brake_step;
                    braking = true;
                } else if (braking) {  // the explicit reset
                    braking = false;
                    r.faults = 0;
                    r.resets++;
                    last_valid = k;
                }
            } else if (m == f.tc) {
                const long answers = std::lround(in[f.tc_step]);
                if (cfg.lockstep && answers != k) continue;  // a stale command: not for this state
                // like the robot's torque-limit reflex: a command beyond a limit is not applied; without valid
                // commands the watchdog brakes (a lock-step controller is not waited for: the state steps on)
                bool within = true, smooth = true;
                // the rate against the last accepted command, over the steps since it (a real-time command lost
                // on the way leaves a longer interval); 2e-4 Nm: two steps of the DBC's 1e-4 Nm quantisation
                const double max_step_Nm =
                    cfg.rate_max_Nm_s * cfg.dt_s * static_cast<double>(started ? std::max(1L, k - last_valid) : 1L) + 2e-4;
                for (int i = 0; i < arm.dof; ++i) {
                    within = within && std::fabs(in[f.tau[i]]) <= arm.tau_max_Nm[i];
                    smooth = smooth && std::fabs(in[f.tau[i]] - tau_cmd[i]) <= max_step_Nm;
                }
                if (!within || !smooth) {
                    r.faults |= within ? kPlantFaultTorqueRate : kPlantFaultTorqueLimit;
                    r.refused_commands++;
                    if (cfg.lockstep) break;
                    continue;
                }
                for (int i = 0; i < arm.dof; ++i) tau_cmd[i] = in[f.tc_mode] >= 0.5 ? in[f.tau[i]] : 0.0;
                got = true;
                started = true;
                r.commands++;
                r.last_command_step = k;
                last_valid = k;
            }
        }
        if (!started) {
            if (cfg.lockstep) {
                error = "no controller answered the first joint state within " + std::to_string(cfg.startup_wait_s) + " s";
                return false;
            }
            last_valid = k;  // real time: held until the first command
        }
        if (!braking && k - last_valid >= watchdog_steps) {
            braking = true;
            r.faults |= kPlantFaultWatchdog;
            if (r.brake_step < 0) r.brake_step = k;
        }
        sim.brake(braking || !started, arm.tau_max_Nm);
        double g[kMaxJoints] = {0}, tau_f[kMaxJoints] = {0};
        if (scene.gravity_compensation) arm_gravity_at(arm, T_joint, 9.81, g);
        joint_friction(scene.friction, arm.dof, dq, tau_f);
        for (int i = 0; i < arm.dof; ++i) {
            const double cmd = (braking || !started) ? 0.0 : std::fmin(std::fmax(tau_cmd[i], -arm.tau_max_Nm[i]), arm.tau_max_Nm[i]);
            tau_applied[i] = cmd + g[i];
        }
        if (lcm.lcm) {
            // as the type says: simulated time in lock-step, the clock the step ran on in real time
            gt.utime_us = static_cast<int64_t>(std::llround(1e6 * (cfg.lockstep ? static_cast<double>(k) * cfg.dt_s : now_s())));
            gt.step = k;
            gt.sim_time_s = static_cast<double>(k) * cfg.dt_s;
            gt.plant_state = static_cast<int8_t>(braking ? 2 : 1);
            gt.fault_bits = static_cast<int32_t>(r.faults);
            for (int i = 0; i < arm.dof; ++i) {
                gt.q_rad[i] = q[i];
                gt.dq_rad_s[i] = dq[i];
                gt.tau_cmd_Nm[i] = tau_applied[i] - g[i];
                gt.tau_friction_Nm[i] = tau_f[i];
            }
            for (int i = 0; i < 6; ++i) {
                gt.O_W_human[i] = wr.human[i];
                gt.O_W_disturbance[i] = wr.disturbance[i];
                gt.O_W_contact[i] = wr.contact[i];
            }
            for (int i = 0; i < 3; ++i) {
                gt.O_p_human_target_m[i] = wr.target_m[i];
                gt.O_v_human_target_m_s[i] = wr.target_v_m_s[i];
                gt.O_p_task_origin_m[i] = world.origin_m()[i];
            }
            gt.human_pass = wr.pass;
            gt.human_target_moving = wr.target_moving ? 1 : 0;
            if (const Door *door = world.door()) {
                gt.door_angle_rad = door->angle_rad();
                gt.door_rate_rad_s = door->rate_rad_s();
            }
            const int n = varimp_ground_truth_t_encode(gt_buf, 0, sizeof gt_buf, &gt);
            if (n < 0 || lcm_publish(lcm.lcm, "VARIMP_GROUND_TRUTH", gt_buf, static_cast<unsigned>(n)) != 0) {
                error = "publishing the ground truth on LCM failed";
                return false;
            }
        }
        for (int n = 0; lcm.lcm && source == HumanSource::Lcm && n < 16; ++n) {  // drain, bounded
            const int rc = lcm_handle_timeout(lcm.lcm, 0);
            if (rc < 0) { error = "reading LCM failed"; return false; }
            if (rc == 0) break;
        }
        world.apply(wr, p_tcp, t);
        double tau_net[kMaxJoints];
        for (int i = 0; i < arm.dof; ++i) tau_net[i] = tau_applied[i] + tau_f[i];
        sim.step(tau_net);
        r.steps = k + 1;
    }
    r.wall_s = now_s() - t_start;
    r.rx = rx.stats;
    r.link = link.stats;
    if (source == HumanSource::Lcm) {
        r.human_msgs = lcm_human.accepted;
        r.human_rejected = lcm_human.rejected;
    }
    return true;
}

}  // namespace varimp
