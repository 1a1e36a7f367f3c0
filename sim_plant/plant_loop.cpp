#include "plant_loop.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include <lcm/lcm.h>

#include "ode_arm.hpp"
#include "varimp_ground_truth_t.h"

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
    const vi_dbc_message *js, *tc, *ps, *es;
    int q[kMaxJoints], qd[kMaxJoints], tau_j[kMaxJoints], tau[kMaxJoints];
    int js_step, js_mode, tc_step, tc_mode, ps_state, ps_faults, ps_step, ps_age, es_active;
    uint8_t js_counter = 0, ps_counter = 0;
};

bool map_frames(Frames &f, int dof, std::string &error)
{
    f.js = vi_dbc_find_name("JointState");
    f.tc = vi_dbc_find_name("TorqueCommand");
    f.ps = vi_dbc_find_name("PlantStatus");
    f.es = vi_dbc_find_name("EmergencyStop");
    if (!f.js || !f.tc || !f.ps || !f.es || vi_signal_series(f.js, "Q", dof, f.q) || vi_signal_series(f.js, "Qd", dof, f.qd) ||
        vi_signal_series(f.js, "TauJ", dof, f.tau_j) || vi_signal_series(f.tc, "Tau", dof, f.tau)) {
        error = "the DBC lacks the JointState/TorqueCommand/PlantStatus/EmergencyStop signals this plant needs";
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
    return true;
}

// Values of a signal clipped into its DBC range, so that a state beyond it is still sent (saturated).
double clip(const vi_dbc_message *m, int i, double v)
{
    return std::fmin(std::fmax(v, m->signals[i].minimum), m->signals[i].maximum);
}

// TCP pose and twist from the model at (q, dq): what the ground truth reports.
void tcp_state(const ArmModel &arm, const double *q, const double *dq, varimp_ground_truth_t &gt)
{
    Eigen::Isometry3d T[kMaxJoints], tcp;
    arm_fk(arm, q, T, tcp);
    const Eigen::Vector3d p = tcp.translation();
    Eigen::Vector3d v = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
    for (int i = 0; i < arm.dof; ++i) {
        const Eigen::Vector3d z = T[i].linear() * arm.axis[i];
        v += z.cross(p - T[i].translation()) * dq[i];
        w += z * dq[i];
    }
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

struct Lcm {
    lcm_t *lcm = nullptr;
    ~Lcm()
    {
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
    if (!sim.init(arm, cfg.q0_rad, cfg.dt_s, 9.81, error)) return false;
    Door door;
    if (cfg.door) {
        Eigen::Isometry3d T[kMaxJoints], tcp;
        arm_fk(arm, cfg.q0_rad, T, tcp);
        if (!door.init(sim.world(), sim.body(arm.dof - 1), tcp.translation(), cfg.door_params, error)) return false;
    }
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    r = PlantReport{};
    Lcm lcm;
    if (cfg.lcm_url && !(lcm.lcm = lcm_create(cfg.lcm_url))) {
        error = std::string("cannot open LCM at '") + cfg.lcm_url + "' (udpm needs a multicast route)";
        return false;
    }
    static uint8_t gt_buf[4096];  // ground truth encoded here: no allocation in the loop
    const long steps = std::lround(cfg.duration_s / cfg.dt_s);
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
        sim.state(q, dq);
        for (int i = 0; i < arm.dof; ++i) {
            v[f.q[i]] = clip(f.js, f.q[i], q[i]);
            v[f.qd[i]] = clip(f.js, f.qd[i], dq[i]);
            v[f.tau_j[i]] = clip(f.js, f.tau_j[i], tau_applied[i]);
        }
        v[f.js_step] = static_cast<double>(k);
        v[f.js_mode] = (braking ? 1 : 0) | (cfg.gravity_compensation ? 2 : 0) | (cfg.lockstep ? 4 : 0);
        if (!send(f.js, v, f.js_counter)) return false;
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
            if (m == f.es) {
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
        double g[kMaxJoints] = {0};
        if (cfg.gravity_compensation) arm_gravity(arm, q, 9.81, g);
        for (int i = 0; i < arm.dof; ++i) {
            const double cmd = (braking || !started) ? 0.0 : std::fmin(std::fmax(tau_cmd[i], -arm.tau_max_Nm[i]), arm.tau_max_Nm[i]);
            tau_applied[i] = cmd + g[i];
        }
        if (lcm.lcm) {
            varimp_ground_truth_t gt{};
            gt.utime_us = static_cast<int64_t>(std::llround(static_cast<double>(k) * cfg.dt_s * 1e6));
            gt.step = k;
            gt.sim_time_s = static_cast<double>(k) * cfg.dt_s;
            gt.plant_state = static_cast<int8_t>(braking ? 2 : 1);
            gt.fault_bits = static_cast<int32_t>(r.faults);
            for (int i = 0; i < arm.dof; ++i) {
                gt.q_rad[i] = q[i];
                gt.dq_rad_s[i] = dq[i];
                gt.tau_cmd_Nm[i] = tau_applied[i] - g[i];
            }
            tcp_state(arm, q, dq, gt);
            if (cfg.door) {
                gt.door_angle_rad = door.angle_rad();
                gt.door_rate_rad_s = door.rate_rad_s();
            }
            const int n = varimp_ground_truth_t_encode(gt_buf, 0, sizeof gt_buf, &gt);
            if (n < 0 || lcm_publish(lcm.lcm, "VARIMP_GROUND_TRUTH", gt_buf, static_cast<unsigned>(n)) != 0) {
                error = "publishing the ground truth on LCM failed";
                return false;
            }
        }
        if (cfg.door) door.apply(static_cast<double>(k) * cfg.dt_s);
        sim.step(tau_applied);
        r.steps = k + 1;
    }
    r.wall_s = now_s() - t_start;
    r.rx = rx.stats;
    r.link = link.stats;
    return true;
}

}  // namespace varimp
