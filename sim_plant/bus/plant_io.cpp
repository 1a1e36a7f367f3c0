#include "plant_io.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <iterator>

#include "door.hpp"
#include "plant_loop.hpp"

extern "C" {
#include "common/vi_error.h"
#include "common/vi_realtime.h"
}

namespace varimp {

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

void ground_truth_of(const ArmModel &arm, const Sensed &s, const SceneWorld &world, long k, double dt_s, double t_s,
                     const vi_plant_guard_state &guard, const double *tau_motor_Nm, const double *tau_friction_Nm,
                     varimp_ground_truth_t &gt)
{
    gt.utime_us = static_cast<int64_t>(std::llround(1e6 * t_s));
    gt.step = k;
    gt.sim_time_s = static_cast<double>(k) * dt_s;
    gt.plant_state = static_cast<int8_t>(guard.braking ? VI_PLANT_STATUS_STATE_BRAKING : VI_PLANT_STATUS_STATE_RUNNING);
    gt.fault_bits = static_cast<int32_t>(guard.faults);
    for (int i = 0; i < arm.dof; ++i) {
        gt.q_rad[i] = s.q[i];
        gt.dq_rad_s[i] = s.dq[i];
        gt.tau_cmd_Nm[i] = tau_motor_Nm[i];
        gt.tau_friction_Nm[i] = tau_friction_Nm[i];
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
}

vi_ft_wrench_msg ft_wrench_of(const SceneWrenches &wr, HumanSource source)
{
    vi_ft_wrench_msg ft{};
    ft.Source = source == HumanSource::Lcm ? VI_FT_WRENCH_SOURCE_LCM_MESSAGE : VI_FT_WRENCH_SOURCE_PLANT_OPERATOR_MODEL;
    ft.Fx = wr.human[0];
    ft.Fy = wr.human[1];
    ft.Fz = wr.human[2];
    ft.Tx = wr.human[3];
    ft.Ty = wr.human[4];
    ft.Tz = wr.human[5];
    vi_ft_wrench_clip(&ft);
    return ft;
}

void StateDelay::apply(long k, vi_joint_state_msg &js)
{
    if (steps <= 0) return;
    past[k % (steps + 1)] = js;
    const vi_joint_state_msg &old = past[(k < steps ? 0 : k - steps) % (steps + 1)];
    std::copy(std::begin(old.Q), std::end(old.Q), js.Q);
    std::copy(std::begin(old.Qd), std::end(old.Qd), js.Qd);
    std::copy(std::begin(old.TauJ), std::end(old.TauJ), js.TauJ);
}

bool PlantBus::send_step(const Sensed &s, long k, HumanSource human, const vi_plant_node &node)
{
    vi_can_frame out[3];
    int n = 0, rc = vi_joint_state_pack(&s.js, counters.joint_state++, &out[n++]);
    if (rc == VI_OK && human != HumanSource::Can) {
        const vi_ft_wrench_msg ft = ft_wrench_of(s.wr, human);
        rc = vi_ft_wrench_pack(&ft, counters.ft_wrench++, &out[n++]);
    }
    if (rc == VI_OK && vi_plant_node_status_due(k)) {
        vi_plant_status_msg ps;
        vi_plant_node_status(&node, k, &ps);
        rc = vi_plant_status_pack(&ps, counters.plant_status++, &out[n++]);
    }
    return rc == VI_OK ? send(out, n, "JointState, FtWrench, PlantStatus") : fail("packing the step's frames", rc);
}

bool PlantBus::send_state(const vi_joint_state_msg &js)
{
    vi_can_frame frame;
    const int rc = vi_joint_state_pack(&js, counters.joint_state++, &frame);
    return rc == VI_OK ? send(&frame, 1, "JointState") : fail("packing JointState", rc);
}

bool PlantBus::send(const vi_can_frame *frames, int n, const char *names)
{
    const int rc = vi_can_send_sealed(&link, auth, frames, n);
    return rc == VI_OK || fail((std::string("sending ") + names).c_str(), rc);
}

bool PlantBus::failed_receive(int rc) { return fail("receiving", rc); }

bool PlantBus::fail(const char *what, int rc)
{
    error = std::string(what) + ": " + vi_strerror(rc) +
            (rc == VI_E_SYS ? std::string(" (") + std::strerror(errno) + ")" : "");
    return false;
}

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

vi_plant_node_params plant_node_params(const ArmModel &arm, const PlantConfig &cfg, double repeat_s)
{
    vi_plant_node_params np{};
    np.guard.dof = arm.dof;
    std::memcpy(np.guard.tau_max_Nm, arm.tau_max_Nm, sizeof np.guard.tau_max_Nm);
    np.guard.rate_max_Nm_s = cfg.rate_max_Nm_s;
    np.guard.dt_s = cfg.dt_s;
    np.guard.watchdog_steps = std::max(1L, std::lround(cfg.params.watchdog_ms * 1e-3 / cfg.dt_s));
    np.lockstep = cfg.lockstep;
    np.lockstep_wait_s = 1e-3 * cfg.params.lockstep_wait_ms;
    np.startup_wait_s = cfg.params.startup_wait_s;
    np.repeat_s = repeat_s;
    np.pace = cfg.lockstep && cfg.params.pace > 0.0 ? cfg.params.pace : 0.0;
    return np;
}

std::string no_answer_hint(const vi_frame_auth *auth)
{
    if (!auth) return "";
    switch (vi_frame_auth_start_verdict(auth)) {
    case VI_E_AUTH: return " (frames failed authentication: the controller's --auth-key differs from this one)";
    case VI_E_PENDING: return " (frames came without authentication tags: the controller runs without --auth-key)";
    default: return " (with --auth-key: a controller with another key cannot answer)";
    }
}

void node_report(const vi_plant_node &node, PlantReport &r)
{
    const vi_plant_guard_state &guard = node.guard;
    r.last_command_step = node.last_command_step;
    r.rx = node.rx.stats;
    r.authenticated = node.rx.auth != nullptr;
    if (node.rx.auth) r.auth = node.rx.auth->stats;
    r.commands = guard.commands;
    r.refused_commands = guard.refused;
    r.brake_step = guard.brake_step;
    r.resets = guard.resets;
    r.faults = guard.faults;
}

bool wrench_from_can(const vi_ft_wrench_msg &ft, const HumanParams &human, Wrench6 &w)
{
    const double F[3] = {ft.Fx, ft.Fy, ft.Fz}, T[3] = {ft.Tx, ft.Ty, ft.Tz};
    if (!wrench_within(F, T, human.max_force_N, human.max_torque_Nm)) return false;
    w << F[0], F[1], F[2], T[0], T[1], T[2];
    return true;
}

namespace {

void on_human_force(const lcm_recv_buf_t *, const char *, const varimp_human_force_t *m, void *user)
{
    PlantLcm &h = *static_cast<PlantLcm *>(user);
    const double t = vi_monotonic_s();
    if (h.window_start_s < 0 || t - h.window_start_s >= 1.0) {
        h.window_start_s = t;
        h.in_window = 0;
    }
    const bool ok = static_cast<double>(++h.in_window) <= h.max_rate_hz && m->valid_for_ms > 0 &&
                    m->valid_for_ms <= 10000 && wrench_within(m->O_F_N, m->O_T_Nm, h.max_force_N, h.max_torque_Nm);
    if (!ok) {
        h.rejected++;
        return;
    }
    h.msg = *m;
    h.fresh = true;
    h.accepted++;
}

}  // namespace

PlantLcm::~PlantLcm()
{
    if (human) varimp_human_force_t_unsubscribe(lcm, human);
    if (lcm) lcm_destroy(lcm);
}

bool PlantLcm::open(const char *url, const HumanParams &h, bool subscribe, std::string &error)
{
    if (url && !(lcm = lcm_create(url))) {
        error = std::string("cannot open LCM at '") + url + "' (udpm needs a multicast route)";
        return false;
    }
    max_force_N = h.max_force_N;
    max_torque_Nm = h.max_torque_Nm;
    max_rate_hz = h.max_rate_hz;
    if (!subscribe) return true;
    if (!lcm) {
        error = "human.source = \"lcm\" needs an LCM URL (--lcm)";
        return false;
    }
    human = varimp_human_force_t_subscribe(lcm, "VARIMP_HUMAN_FORCE", on_human_force, this);
    return true;
}

bool PlantLcm::publish(const varimp_ground_truth_t &gt)
{
    const int n = varimp_ground_truth_t_encode(gt_buf, 0, sizeof gt_buf, &gt);
    return n >= 0 && lcm_publish(lcm, "VARIMP_GROUND_TRUTH", gt_buf, static_cast<unsigned>(n)) == 0;
}

bool PlantLcm::take_human(Wrench6 &w, double &valid_s)
{
    if (!fresh) return false;
    fresh = false;
    w << msg.O_F_N[0], msg.O_F_N[1], msg.O_F_N[2], msg.O_T_Nm[0], msg.O_T_Nm[1], msg.O_T_Nm[2];
    valid_s = 1e-3 * msg.valid_for_ms;
    return true;
}

bool PlantLcm::drain()
{
    for (int n = 0; human && n < 16; ++n) {
        const int rc = lcm_handle_timeout(lcm, 0);
        if (rc < 0) return false;
        if (rc == 0) break;
    }
    return true;
}

}  // namespace varimp
