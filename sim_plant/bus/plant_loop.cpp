#include "plant_loop.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

#include <lcm/lcm.h>

#include "joint_friction.hpp"
#include "ode_arm.hpp"
#include "scene_world.hpp"
#include "varimp_ground_truth_t.h"
#include "varimp_human_force_t.h"

extern "C" {
#include "common/vi_error.h"
#include "common/vi_realtime.h"
#include "protocol/varimp_frames.h"
}

namespace varimp {
namespace {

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

// The latest human_force_t from LCM (human.source = "lcm"), checked before it is used.
struct LcmHuman {
    varimp_human_force_t msg{};
    bool fresh = false;
    long accepted = 0, rejected = 0;
    double max_force_N = 0.0, max_torque_Nm = 0.0, max_rate_hz = 0.0;
    double window_start_s = -1.0;  // the rate bound: messages counted per 1 s window
    long in_window = 0;
};

void on_human_force(const lcm_recv_buf_t *, const char *, const varimp_human_force_t *m, void *user)
{
    LcmHuman &h = *static_cast<LcmHuman *>(user);
    const double t = vi_monotonic_s();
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

// What one step measured: the arm's state and kinematics, and the scene's wrenches on it.
struct Sensed {
    double q[kMaxJoints], dq[kMaxJoints];
    Eigen::Isometry3d T_joint[kMaxJoints], T_tcp;
    varimp_ground_truth_t gt{};
    SceneWrenches wr;
    vi_joint_state_msg js{};
};

// The plant process: the arm and its world, its guard, and the bus around them.
struct Plant {
    const ArmModel &arm;
    const PlantConfig &cfg;
    vi_can_link &link;
    volatile sig_atomic_t *running;
    PlantReport &r;
    std::string &error;
    OdeArm sim;
    SceneWorld world;
    vi_frame_rx rx{};
    vi_plant_guard_params gp{};
    vi_plant_guard_state guard{};
    Lcm lcm;
    LcmHuman lcm_human;
    uint8_t js_counter = 0, ps_counter = 0, ft_counter = 0;
    double tau_applied[kMaxJoints] = {0};  // last step's motor torque + gravity compensation (TauJ) [Nm]
    double next_tick = 0.0;
    uint8_t gt_buf[4096] = {0};  // ground truth encoded here: no allocation in the loop

    Plant(const ArmModel &a, const PlantConfig &c, vi_can_link &l, volatile sig_atomic_t *run, PlantReport &rep, std::string &err)
        : arm(a), cfg(c), link(l), running(run), r(rep), error(err) {}

    bool init()
    {
        const Scene &scene = cfg.scene;
        if (!sim.init(arm, scene.q0_rad, cfg.dt_s, 9.81, error)) return false;
        Eigen::Isometry3d T[kMaxJoints], tcp;
        arm_fk(arm, scene.q0_rad, T, tcp);
        if (!world.init(scene, sim, tcp.translation(), error)) return false;
        if (cfg.practice_out) {
            if (scene.human.source != HumanSource::Model) {
                error = "--practice-out needs the operator model (scene human.source = \"model\")";
                return false;
            }
            world.start_practice();
        }
        vi_frame_rx_init(&rx, 16, 8);
        gp.dof = arm.dof;
        std::memcpy(gp.tau_max_Nm, arm.tau_max_Nm, sizeof gp.tau_max_Nm);
        gp.rate_max_Nm_s = cfg.rate_max_Nm_s;
        gp.dt_s = cfg.dt_s;
        gp.watchdog_steps = std::max(1L, std::lround(cfg.watchdog_ms * 1e-3 / cfg.dt_s));
        vi_plant_guard_init(&guard);
        r = PlantReport{};
        if (cfg.lcm_url && !(lcm.lcm = lcm_create(cfg.lcm_url))) {
            error = std::string("cannot open LCM at '") + cfg.lcm_url + "' (udpm needs a multicast route)";
            return false;
        }
        lcm_human.max_force_N = scene.human.max_force_N;
        lcm_human.max_torque_Nm = scene.human.max_torque_Nm;
        lcm_human.max_rate_hz = scene.human.max_rate_hz;
        if (scene.human.source == HumanSource::Lcm) {
            if (!lcm.lcm) { error = "human.source = \"lcm\" needs an LCM URL (--lcm)"; return false; }
            lcm.human = varimp_human_force_t_subscribe(lcm.lcm, "VARIMP_HUMAN_FORCE", on_human_force, &lcm_human);
        }
        return true;
    }

    bool run()
    {
        const long steps = std::lround(cfg.scene.duration_s / cfg.dt_s);
        const double t_start = vi_monotonic_s();
        next_tick = t_start;
        static Sensed s;  // large (kinematics, ground truth): out of the stack frame
        double t = t_start;
        const auto lap = [&](PlantReport::Phase ph) {  // closes phase ph at now (a clock read: a system call in UML)
            if (!cfg.profile) return;
            const double now = vi_monotonic_s();
            r.phase_s[ph] += now - t;
            t = now;
        };
        for (long k = 0; k < steps && *running; ++k) {
            sense(k, s);
            lap(PlantReport::kSense);
            if (!send_outputs(k, s)) return false;
            lap(PlantReport::kSend);
            if (!receive(k, s.js)) return false;
            lap(PlantReport::kWait);
            if (k == 0) {  // the controller's start is not a step's cost
                t = vi_monotonic_s();
                r.startup_s = t - t_start;
                for (double &p : r.phase_s) p = 0.0;
            }
            vi_plant_guard_tick(&guard, &gp, k);
            if (!actuate(k, s, lap)) return false;
            r.steps = k + 1;
        }
        r.wall_s = vi_monotonic_s() - t_start;
        r.running_wall_s = r.steps > 0 ? r.wall_s - r.startup_s : 0.0;
        report();
        return true;
    }

    // The state of step k, its kinematics, the scene's wrenches and the JointState that reports them.
    void sense(long k, Sensed &s)
    {
        sim.state(s.q, s.dq);
        s.gt = varimp_ground_truth_t{};
        arm_fk(arm, s.q, s.T_joint, s.T_tcp);
        tcp_state(arm, s.T_joint, s.T_tcp, s.dq, s.gt);
        if (lcm_human.fresh) {  // an LCM message read last step holds for its own validity time
            lcm_human.fresh = false;
            const varimp_human_force_t &m = lcm_human.msg;
            Eigen::Matrix<double, 6, 1> w;
            w << m.O_F_N[0], m.O_F_N[1], m.O_F_N[2], m.O_T_Nm[0], m.O_T_Nm[1], m.O_T_Nm[2];
            world.set_external_human(w, vi_monotonic_s() + 1e-3 * m.valid_for_ms);
        }
        // the wall clock only times an external human's force (Can, Lcm): read it only then (a system call in UML)
        const bool external = cfg.scene.human.source == HumanSource::Can || cfg.scene.human.source == HumanSource::Lcm;
        s.wr = world.evaluate(static_cast<double>(k) * cfg.dt_s, Eigen::Vector3d(s.gt.O_p_TCP_m), Eigen::Vector3d(s.gt.O_v_TCP),
                              external ? vi_monotonic_s() : 0.0);
        s.js = vi_joint_state_msg{};
        for (int i = 0; i < arm.dof; ++i) {
            s.js.Q[i] = s.q[i];
            s.js.Qd[i] = s.dq[i];
            s.js.TauJ[i] = tau_applied[i];
        }
        s.js.Step = static_cast<double>(k);
        s.js.PlantMode = (guard.braking ? VI_JOINT_STATE_PLANT_MODE_BRAKED : 0) |
                         (cfg.scene.gravity_compensation ? VI_JOINT_STATE_PLANT_MODE_GRAVITY_COMPENSATED : 0) |
                         (cfg.lockstep ? VI_JOINT_STATE_PLANT_MODE_LOCKSTEP : 0);
        vi_joint_state_clip(&s.js);  // a state beyond a signal's range is still sent, saturated
    }

    // Packs m as the next frame of out[n] (counted in n); false with the error message if it cannot be packed.
    template <typename Msg>
    bool pack(int (*packer)(const Msg *, uint8_t, vi_can_frame *), const Msg &m, uint8_t &counter, const char *name,
              vi_can_frame *out, int &n)
    {
        const int rc = packer(&m, counter++, &out[n]);
        if (rc != VI_OK) error = std::string("packing ") + name + ": " + vi_strerror(rc);
        n += rc == VI_OK;
        return rc == VI_OK;
    }

    bool send_frames(const vi_can_frame *frames, int n, const char *names)
    {
        const int rc = vi_can_send_many(&link, frames, n);
        if (rc != VI_OK) error = std::string("sending ") + names + ": " + vi_strerror(rc) + (rc == VI_E_SYS ? std::string(" (") + std::strerror(errno) + ")" : "");
        return rc == VI_OK;
    }

    // JointState, the F/T sensor's FtWrench (unless the human comes from CAN) and every 10 steps PlantStatus,
    // in this order and in one system call
    bool send_outputs(long k, const Sensed &s)
    {
        vi_can_frame out[3];
        int n = 0;
        if (!pack(vi_joint_state_pack, s.js, js_counter, "JointState", out, n)) return false;
        if (cfg.scene.human.source != HumanSource::Can) {
            vi_ft_wrench_msg ft{};
            ft.Source = cfg.scene.human.source == HumanSource::Lcm ? VI_FT_WRENCH_SOURCE_LCM_MESSAGE : VI_FT_WRENCH_SOURCE_PLANT_OPERATOR_MODEL;
            ft.Fx = s.wr.human[0]; ft.Fy = s.wr.human[1]; ft.Fz = s.wr.human[2];
            ft.Tx = s.wr.human[3]; ft.Ty = s.wr.human[4]; ft.Tz = s.wr.human[5];
            vi_ft_wrench_clip(&ft);
            if (!pack(vi_ft_wrench_pack, ft, ft_counter, "FtWrench", out, n)) return false;
        }
        if (k % 10 == 0) {
            vi_plant_status_msg ps{};
            ps.State = guard.braking ? VI_PLANT_STATUS_STATE_BRAKING : VI_PLANT_STATUS_STATE_RUNNING;
            ps.Faults = guard.faults;
            ps.Step = static_cast<double>(k);
            ps.CmdAge = std::fmin(65535.0, static_cast<double>(k - guard.last_valid) * cfg.dt_s * 1e3);
            if (!pack(vi_plant_status_pack, ps, ps_counter, "PlantStatus", out, n)) return false;
        }
        return send_frames(out, n, "JointState, FtWrench, PlantStatus");
    }

    // Lock-step: until the command for k comes (receive_lockstep); braked, only up to one dt_s of wall time (then
    // it steps on), so a controller that is slower than the plant still finds a state it can answer after a release.
    // The first state is repeated every 10 ms until a controller answers (startup_wait_s). Real time: until the
    // next tick of the 1 kHz clock.
    bool receive(long k, const vi_joint_state_msg &js)
    {
        if (cfg.lockstep && guard.started && !guard.braking) return receive_lockstep(k);
        const double t_step = vi_monotonic_s();
        const double wait_until = !cfg.lockstep    ? (next_tick += cfg.dt_s)
                                  : !guard.started ? t_step + cfg.startup_wait_s
                                                   : t_step + cfg.dt_s;  // braked
        constexpr double kRepeat_s = 0.01;  // a controller that opened its link after the first state sent starts within this
        double next_repeat = t_step + kRepeat_s;
        bool got = false;
        while (!(cfg.lockstep && got)) {
            if (cfg.lockstep && !guard.started && vi_monotonic_s() >= next_repeat) {
                vi_can_frame frame;
                int n = 0;
                if (!pack(vi_joint_state_pack, js, js_counter, "JointState", &frame, n) || !send_frames(&frame, 1, "JointState")) return false;
                next_repeat += kRepeat_s;
            }
            const double left = wait_until - vi_monotonic_s();
            if (left <= 0 && !cfg.lockstep) break;
            const double slice = (cfg.lockstep && !guard.started) ? std::fmin(left, next_repeat - vi_monotonic_s()) : left;
            vi_can_frame frame;
            const int n = vi_can_recv(&link, &frame, slice > 0 ? static_cast<int64_t>(slice * 1e6) : 0);
            if (n < 0) return receive_failed(n);
            if (n == 0) {
                if (vi_monotonic_s() >= wait_until || !*running) break;
                continue;
            }
            const int verdict = on_frame(k, frame);
            got = got || verdict == 1;
            if (verdict == -1 && cfg.lockstep) break;  // a refused command ends the wait: the watchdog counts it
        }
        if (!guard.started && cfg.lockstep) {
            error = "no controller answered the first joint state within " + std::to_string(cfg.startup_wait_s) + " s";
            return false;
        }
        return true;
    }

    // Lock-step, running: the command for k within lockstep_wait_ms, one budget that the link's waits keep (no
    // clock read a step: in User-Mode Linux each is a system call of ~35 us). Past it the watchdog counts the step.
    bool receive_lockstep(long k)
    {
        int64_t left_us = std::llround(cfg.lockstep_wait_ms * 1e3);
        for (;;) {
            vi_can_frame frame;
            const int n = vi_can_recv_within(&link, &frame, &left_us);
            if (n < 0) return receive_failed(n);
            if (n == 0 && (left_us == 0 || !*running)) return true;
            if (n == 1 && on_frame(k, frame) != 0) return true;  // accepted, or refused (the watchdog counts it)
        }
    }

    bool receive_failed(int rc)
    {
        error = std::string("receiving: ") + vi_strerror(rc) + " (" + std::strerror(errno) + ")";
        return false;
    }

    // 1: the command for k was accepted, -1: a command was refused, 0: anything else
    int on_frame(long k, const vi_can_frame &frame)
    {
        const vi_dbc_message *m;
        double v[VI_DBC_MAX_SIGNALS];
        if (vi_frame_accept(&rx, &frame, &m, v) != VI_OK) return 0;
        if (m == &vi_dbc_messages[VI_MSG_FT_WRENCH]) {
            if (cfg.scene.human.source == HumanSource::Can) on_can_human(v);
        } else if (m == &vi_dbc_messages[VI_MSG_EMERGENCY_STOP]) {
            vi_emergency_stop_msg es;
            vi_emergency_stop_read(v, &es);
            vi_plant_guard_estop(&guard, k, es.Active >= 0.5);
        } else if (m == &vi_dbc_messages[VI_MSG_TORQUE_COMMAND]) {
            vi_torque_command_msg tc;
            vi_torque_command_read(v, &tc);
            if (cfg.lockstep && std::lround(tc.StateStep) != k) return 0;  // a stale command: not for this state
            if (!vi_plant_guard_command(&guard, &gp, k, tc.Tau, tc.CmdMode >= 0.5)) return -1;
            r.last_command_step = k;
            return 1;
        }
        return 0;
    }

    void on_can_human(const double *v)
    {
        vi_ft_wrench_msg ft;
        vi_ft_wrench_read(v, &ft);
        const double F[3] = {ft.Fx, ft.Fy, ft.Fz}, T[3] = {ft.Tx, ft.Ty, ft.Tz};
        if (!wrench_within(F, T, cfg.scene.human.max_force_N, cfg.scene.human.max_torque_Nm)) {
            r.human_rejected++;
            return;
        }
        Eigen::Matrix<double, 6, 1> w;
        w << F[0], F[1], F[2], T[0], T[1], T[2];
        world.set_external_human(w, vi_monotonic_s() + 1e-3 * cfg.scene.human.can_timeout_ms);
        r.human_msgs++;
    }

    // The guard's torque on top of gravity compensation, the ground truth, then one ODE step.
    template <typename Lap>
    bool actuate(long k, Sensed &s, const Lap &lap)
    {
        sim.brake(vi_plant_guard_held(&guard) != 0, arm.tau_max_Nm);
        double g[kMaxJoints] = {0}, tau_f[kMaxJoints] = {0}, tau_motor[kMaxJoints] = {0}, tau_net[kMaxJoints];
        if (cfg.scene.gravity_compensation) arm_gravity_at(arm, s.T_joint, 9.81, g);
        joint_friction(cfg.scene.friction, arm.dof, s.dq, tau_f);
        vi_plant_guard_torque(&guard, &gp, tau_motor);
        for (int i = 0; i < arm.dof; ++i) tau_applied[i] = tau_motor[i] + g[i];
        lap(PlantReport::kPhysics);
        if (lcm.lcm && !publish_ground_truth(k, s, tau_motor, tau_f)) return false;
        for (int n = 0; lcm.lcm && cfg.scene.human.source == HumanSource::Lcm && n < 16; ++n) {  // drain, bounded
            const int rc = lcm_handle_timeout(lcm.lcm, 0);
            if (rc < 0) { error = "reading LCM failed"; return false; }
            if (rc == 0) break;
        }
        lap(PlantReport::kGroundTruth);
        world.apply(s.wr, Eigen::Vector3d(s.gt.O_p_TCP_m), static_cast<double>(k) * cfg.dt_s);
        for (int i = 0; i < arm.dof; ++i) tau_net[i] = tau_applied[i] + tau_f[i];
        sim.step(tau_net);
        lap(PlantReport::kPhysics);
        return true;
    }

    bool publish_ground_truth(long k, Sensed &s, const double *tau_motor, const double *tau_f)
    {
        varimp_ground_truth_t &gt = s.gt;
        // as the type says: simulated time in lock-step, the clock the step ran on in real time
        gt.utime_us = static_cast<int64_t>(std::llround(1e6 * (cfg.lockstep ? static_cast<double>(k) * cfg.dt_s : vi_monotonic_s())));
        gt.step = k;
        gt.sim_time_s = static_cast<double>(k) * cfg.dt_s;
        gt.plant_state = static_cast<int8_t>(guard.braking ? VI_PLANT_STATUS_STATE_BRAKING : VI_PLANT_STATUS_STATE_RUNNING);
        gt.fault_bits = static_cast<int32_t>(guard.faults);
        for (int i = 0; i < arm.dof; ++i) {
            gt.q_rad[i] = s.q[i];
            gt.dq_rad_s[i] = s.dq[i];
            gt.tau_cmd_Nm[i] = tau_motor[i];
            gt.tau_friction_Nm[i] = tau_f[i];
        }
        for (int i = 0; i < 6; ++i) {
            gt.O_W_human[i] = s.wr.human[i];
            gt.O_W_disturbance[i] = s.wr.disturbance[i];
            gt.O_W_contact[i] = s.wr.contact[i];
        }
        for (int i = 0; i < 3; ++i) {
            gt.O_p_human_target_m[i] = s.wr.target_m[i];
            gt.O_v_human_target_m_s[i] = s.wr.target_v_m_s[i];
            gt.O_p_task_origin_m[i] = world.origin_m()[i];
        }
        gt.human_pass = s.wr.pass;
        gt.human_target_moving = s.wr.target_moving ? 1 : 0;
        if (const Door *door = world.door()) {
            gt.door_angle_rad = door->angle_rad();
            gt.door_rate_rad_s = door->rate_rad_s();
        }
        const int n = varimp_ground_truth_t_encode(gt_buf, 0, sizeof gt_buf, &gt);
        if (n < 0 || lcm_publish(lcm.lcm, "VARIMP_GROUND_TRUTH", gt_buf, static_cast<unsigned>(n)) != 0) {
            error = "publishing the ground truth on LCM failed";
            return false;
        }
        return true;
    }

    void report()
    {
        r.commands = guard.commands;
        r.refused_commands = guard.refused;
        r.brake_step = guard.brake_step;
        r.resets = guard.resets;
        r.faults = guard.faults;
        r.rx = rx.stats;
        r.link = link.stats;
        if (cfg.scene.human.source == HumanSource::Lcm) {
            r.human_msgs = lcm_human.accepted;
            r.human_rejected = lcm_human.rejected;
        }
        r.human_model = cfg.scene.human.source == HumanSource::Model;
        for (int j = 0; j < 3; ++j) {
            r.human_K_N_m[j] = world.human().stiffness_N_m()[j];
            r.human_K_v_Ns_m[j] = world.human().viscosity_Ns_m()[j];
        }
    }

    // the operator's learned feedforward after a practice trial (--practice-out)
    bool write_practice()
    {
        return !cfg.practice_out || write_profile(cfg.practice_out, world.practice_learned(), error);
    }
};

}  // namespace

bool run_plant(const ArmModel &arm, const PlantConfig &cfg, vi_can_link &link, volatile sig_atomic_t *running,
               PlantReport &r, std::string &error)
{
    Plant plant(arm, cfg, link, running, r, error);
    return plant.init() && plant.run() && plant.write_practice();
}

}  // namespace varimp
