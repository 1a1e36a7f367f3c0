// varimp_ctrl: the fixed-step 1 kHz controller process. Every JointState k from the plant is answered by
// one TorqueCommand (StateStep = k) computed by the configured mode's pure step function (ctrl_modes);
// every safety latch lives in the supervisor (supervisor.h), which this loop only feeds. CtrlStatus goes
// out every 10 steps (lock-step) or 10 ms (real time, also while the plant is silent) and at once when a
// joint state is implausible; telemetry (varimp_telemetry_t) on LCM every step. In lock-step the plant
// waits for each answer; in real time the supervisor counts deadline misses (state in to command out
// slower than controller.deadline_us). Everything is allocated before the first state.
#include <getopt.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include <lcm/lcm.h>

#include "app/ctrl_config.hpp"
#include "app/ctrl_modes.hpp"
#include "varimp_telemetry_t.h"

extern "C" {
#include "app/supervisor.h"
#include "common/vi_args.h"
#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "common/vi_realtime.h"
#include "io/can_link.h"
#include "protocol/frame_codec.h"
#include "protocol/varimp_frames.h"
#include "robot/panda_limits.h"
}

static_assert(VI_CTRL_STATUS_STATE_APPROACH == VI_DOOR_APPROACH + 1 && VI_CTRL_STATUS_STATE_DONE == VI_DOOR_DONE + 1,
              "CtrlStatus.State is the door phase + 1 (varimp.dbc)");
static_assert(VI_CTRL_STATUS_MODE_DOOR == static_cast<int>(varimp::CtrlMode::Door) &&
                  VI_CTRL_STATUS_MODE_HOLD == static_cast<int>(varimp::CtrlMode::Hold) &&
                  VI_CTRL_STATUS_MODE_GUIDED == static_cast<int>(varimp::CtrlMode::Guided) &&
                  VI_CTRL_STATUS_MODE_DAMPING == static_cast<int>(varimp::CtrlMode::Damping),
              "CtrlStatus.Mode names the modes as varimp.dbc does");

namespace {

using varimp::Controller;
using varimp::CtrlMode;

volatile sig_atomic_t running = 1;
void on_signal(int) { running = 0; }
constexpr int kDof = 7;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();  // not measured

void usage(FILE *out)
{
    std::fprintf(out,
                 "usage: varimp_ctrl --can URI [--config FILE.toml] [--lockstep] [--steps N] [--duration-s S]\n"
                 "                   [--idle-exit-s S] [--no-lcm] [--damping NMS_RAD] [--offset J:NM ...]\n"
                 "                   [--spin-us US] [--profile] [--rt PRIO]\n"
                 "       varimp_ctrl --config FILE --check      varimp_ctrl --config-help      varimp_ctrl --version\n"
                 "  --can URI           CAN link: %s\n"
                 "  --config FILE       controller configuration (TOML; default: mode = hold, defaults below)\n"
                 "  --check             with --config: validate it, print it resolved, exit\n"
                 "  --config-help       every key with its default, range and unit\n"
                 "  --lockstep          the plant waits for every command (no deadline counting; the clock is the\n"
                 "                      plant's steps, 1 ms each: telemetry utime_us too; 1 step in 10 is timed)\n"
                 "  --steps N           stop after answering N distinct joint states\n"
                 "  --duration-s S      stop after S seconds of wall time\n"
                 "  --idle-exit-s S     stop when no joint state came for S seconds after the first (lock-step: no\n"
                 "                      frame at all)\n"
                 "  --no-lcm            no telemetry (default: varimp_telemetry_t on VARIMP_TELEMETRY every step, to\n"
                 "                      LCM_DEFAULT_URL, LCM's default udpm://239.255.76.67:7667?ttl=0 when unset)\n"
                 "  --rt PRIO           real-time: lock memory (mlockall) and run SCHED_FIFO at PRIO (1..99; needs root\n"
                 "                      or CAP_SYS_NICE); refused settings are an error\n"
                 "  --profile           time each phase of a step (wait, accept, law, send, telemetry, idle) and print\n"
                 "                      the means in the summary (phase_us_per_step)\n"
                 "  --spin-us US        poll the bus for US microseconds before sleeping in a wait (default: 200 in\n"
                 "                      lock-step on more than one CPU, else 0)\n"
                 "  --damping B, --offset J:NM   diagnostic mode damping: tau = offset - B dq (joints 5-7: B/5)\n"
                 "Prints a JSON summary at the end.\n",
                 vi_can_uri_help());
}

struct Options {
    vi_bus_options bus{nullptr, 0, -1.0, 0, -1};  // --can, --lockstep, --duration-s (wall time), --rt, --spin-us
    const char *config_path = nullptr;
    bool check_only = false, use_lcm = true, damping_flags = false, profile = false;
    double idle_exit_s = -1.0, damping = 5.0, offset[kDof] = {0};
    long max_steps = -1;
};

// --offset J:NM
bool parse_offset(char *arg, Options &o)
{
    char *colon = std::strchr(arg, ':');
    long joint;
    double nm;
    if (!colon) { std::fprintf(stderr, "varimp_ctrl: --offset must be JOINT:NM, e.g. 1:2.5, got '%s'\n", arg); return false; }
    *colon = '\0';
    if (vi_parse_long("varimp_ctrl", "--offset joint", arg, 1, kDof, &joint) ||
        vi_parse_double("varimp_ctrl", "--offset torque", colon + 1, -87.0, 87.0, &nm))
        return false;
    o.offset[joint - 1] = nm;
    return true;
}

// -1: go on; else the exit code (help printed, or a bad option reported)
int parse_options(int argc, char **argv, Options &o)
{
    static const option options[] = {
        VI_BUS_LONG_OPTIONS,
        {"config", required_argument, nullptr, 'f'}, {"config-help", no_argument, nullptr, 'H'}, {"steps", required_argument, nullptr, 'n'},
        {"idle-exit-s", required_argument, nullptr, 'i'}, {"no-lcm", no_argument, nullptr, 'L'}, {"profile", no_argument, nullptr, 'p'}, {"damping", required_argument, nullptr, 'b'},
        {"offset", required_argument, nullptr, 'o'}, {nullptr, 0, nullptr, 0}};
    int c;
    while ((c = vi_next_option(argc, argv, options, "varimp_ctrl", &o.bus)) != -1) {
        switch (c) {
        case 'f': o.config_path = optarg; break;
        case 'k': o.check_only = true; break;
        case 'H': std::fputs(varimp::ctrl_config_help().c_str(), stdout); return 0;
        case 'n': if (vi_parse_long("varimp_ctrl", "--steps", optarg, 1, 1000000000L, &o.max_steps)) return 2; break;
        case 'i': if (vi_parse_double("varimp_ctrl", "--idle-exit-s", optarg, 1e-3, 1e6, &o.idle_exit_s)) return 2; break;
        case 'L': o.use_lcm = false; break;
        case 'p': o.profile = true; break;
        case 'b': if (vi_parse_double("varimp_ctrl", "--damping", optarg, 0.0, 100.0, &o.damping)) return 2; o.damping_flags = true; break;
        case 'o': if (!parse_offset(optarg, o)) return 2; o.damping_flags = true; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (!o.check_only && (!o.bus.uri || optind != argc)) { usage(stderr); return 2; }
    return -1;
}

// The configuration with the command line's diagnostic mode on top: -1 to go on, else the exit code.
int configure(const Options &o, Controller &ctl)
{
    std::string error;
    if (o.config_path && !varimp::load_ctrl_config(o.config_path, ctl.cfg, error)) {
        std::fprintf(stderr, "varimp_ctrl: %s\n", error.c_str());
        return 1;
    }
    if (o.check_only) {
        if (!o.config_path) { std::fprintf(stderr, "varimp_ctrl: --check needs --config FILE\n"); return 2; }
        std::fputs(varimp::ctrl_config_toml(ctl.cfg).c_str(), stdout);
        return 0;
    }
    if (o.damping_flags) {
        if (o.config_path && ctl.cfg.mode != CtrlMode::Damping) {
            std::fprintf(stderr, "varimp_ctrl: --damping/--offset select the diagnostic mode; %s sets controller.mode = \"%s\"\n",
                         o.config_path, varimp::ctrl_mode_name(ctl.cfg.mode));
            return 2;
        }
        ctl.cfg.mode = CtrlMode::Damping;
        ctl.cfg.damping_Nms_rad = o.damping;
        std::memcpy(ctl.cfg.offset_Nm, o.offset, sizeof o.offset);
    }
    if (!ctl.prepare(error)) {
        std::fprintf(stderr, "varimp_ctrl: %s\n", error.c_str());
        return 1;
    }
    return -1;
}

// Period of the joint states as this controller sees them (real time: the plant's 1 kHz clock).
struct PeriodStats {
    double sum = 0.0, sq = 0.0, max = 0.0;
    long n = 0, late = 0;
    void add(double T)
    {
        sum += T;
        sq += T * T;
        max = T > max ? T : max;
        late += T > 1.5e-3;
        n++;
    }
    // NaN (null in the summary) before two states: lock-step counts no periods (its clock is the plant's)
    double mean() const { return n ? sum / static_cast<double>(n) : kNaN; }
    double max_s() const { return n ? max : kNaN; }
    double std_dev() const
    {
        if (!n) return kNaN;
        const double var = sq / static_cast<double>(n) - mean() * mean();
        return std::sqrt(var > 0 ? var : 0.0);
    }
};

// The bus side of the controller: frames in, the supervisor fed, commands, status and telemetry out.
struct Loop {
    const Options &o;
    Controller &ctl;
    vi_can_link &link;
    lcm_t *lcm;
    vi_supervisor_params sp{};
    vi_supervisor_state sup{};
    vi_frame_rx rx{};
    uint8_t tc_counter = 0, cs_counter = 0;
    long answered = 0, seq = 0;
    double t0 = 0.0, last_step = -1.0, worst_us = 0.0, window_us = 0.0, last_status_s = -1.0;
    double O_f_h_N[3] = {0, 0, 0}, last_q[kDof] = {0}, last_dq[kDof] = {0};
    PeriodStats periods;
    varimp_telemetry_t tm{};  // the latest step's, sent in CtrlStatus too
    vi_torque_command_msg last_tc{};  // the latest command, sent again for a repeated state in lock-step
    uint8_t tm_buf[8192] = {0};
    // wall time per phase, summed after the first answer [s]: waiting on the bus, accepting and checking frames, the mode's law,
    // packing and sending, the telemetry
    // (and idle: waits that ended without a frame, up to the last answered state: the --idle-exit-s
    // at the end is no step's cost)
    enum Phase { kWait, kAccept, kLaw, kSend, kTelemetry, kIdle, kPhases };
    double phase_s[kPhases] = {0};
    double idle_s_at_last_answer = 0.0;
    double lap_t = 0.0;
    void lap(Phase ph)  // a clock read: a system call in UML, so only with --profile
    {
        if (!o.profile) return;
        const double now = vi_monotonic_s();
        phase_s[ph] += now - lap_t;
        lap_t = now;
    }

    Loop(const Options &opt, Controller &c, vi_can_link &l, lcm_t *lc) : o(opt), ctl(c), link(l), lcm(lc)
    {
        sp = ctl.cfg.supervisor;
        sp.lockstep = o.bus.lockstep;
        vi_supervisor_init(&sup);
        vi_frame_rx_init(&rx, 16, 8);
    }

    // The loop's clock (the supervisor's, the dead-man's for the human's force, telemetry's utime_us): the wall
    // clock in real time; in lock-step the plant's time, the latest state's step (a wrench that came after
    // state k is from step k), since the plant stands still while a held-up controller catches up, and a run
    // must not depend on how long that took [s]
    double clock_s(double wall_s, double step) const { return o.bus.lockstep ? std::fmax(step, 0.0) * 1e-3 : wall_s; }

    // How long one wait for a frame lasts: real time 5 ms (the heartbeat and staleness are due between
    // frames); lock-step --idle-exit-s (2 s without it), so that a wait that ends empty is the idle exit [us]
    int64_t wait_us() const
    {
        if (!o.bus.lockstep) return 5;
        return static_cast<int64_t>(1e6 * (o.idle_exit_s > 0 ? o.idle_exit_s : 2.0));
    }

    uint64_t rejected() const { return rx.stats.unknown_id + rx.stats.bad_length + rx.stats.bad_crc + rx.stats.bad_counter; }

    // 0 on a clean end, 1 after reporting a link or LCM failure
    int run()
    {
        t0 = lap_t = vi_monotonic_s();
        while (running && (o.max_steps < 0 || answered < o.max_steps) && (o.bus.duration_s < 0 || vi_monotonic_s() - t0 < o.bus.duration_s)) {
            vi_can_frame frame;
            const int got = vi_can_recv(&link, &frame, wait_us());
            lap(got > 0 ? kWait : kIdle);
            if (got < 0) { std::fprintf(stderr, "varimp_ctrl: receiving: %s (%s)\n", vi_strerror(got), std::strerror(errno)); return 1; }
            const int rc = got == 0 ? idle() : on_frame(frame);
            lap(kAccept);  // what is left of this frame's handling: its checks
            if (rc != -1) return rc;
        }
        return 0;
    }

    // No frame: staleness, the heartbeat, the idle exit. -1 to go on, else the exit code.
    int idle()
    {
        // lock-step: no stale state or heartbeat while the plant's time stands still; a whole wait without a frame
        // after a state is the idle exit (read from no clock: one costs a system call in User-Mode Linux)
        if (o.bus.lockstep) return o.idle_exit_s > 0 && sup.last_state_s >= 0.0 ? 0 : -1;
        const double t = vi_monotonic_s();
        vi_supervisor_tick(&sup, &sp, t);
        if (ctl.ready && t - last_status_s >= 10e-3 && send_status() != VI_OK) {
            std::fprintf(stderr, "varimp_ctrl: sending the heartbeat failed\n");
            return 1;
        }
        return o.idle_exit_s > 0 && sup.last_state_s > 0 && t - sup.last_state_s > o.idle_exit_s ? 0 : -1;
    }

    int on_frame(const vi_can_frame &frame)
    {
        // the wall clock when a frame came: in real time every frame's; in lock-step (whose clock is the plant's
        // steps) only the state of each 10th step, which times its step (a clock read costs ~35 us in UML)
        const bool timed = !o.bus.lockstep || (frame.id == VI_JOINT_STATE_ID && answered % 10 == 0);
        const double t_in = timed ? vi_monotonic_s() : kNaN;
        const vi_dbc_message *m;
        double v[VI_DBC_MAX_SIGNALS];
        const int verdict = vi_frame_accept(&rx, &frame, &m, v);
        if (verdict == VI_OK && m == &vi_dbc_messages[VI_MSG_FT_WRENCH]) {
            // lock-step: the plant repeats its first state alone until a controller answers, so whether step 0's
            // wrench is heard depends on when this program started; wrenches count from step 1's on, and a run
            // does not depend on it (test_determinism: the controller started before or after the plant)
            if (o.bus.lockstep && last_step <= 0.0) return -1;
            vi_ft_wrench_msg ft;
            vi_ft_wrench_read(v, &ft);
            O_f_h_N[0] = ft.Fx; O_f_h_N[1] = ft.Fy; O_f_h_N[2] = ft.Fz;
            vi_supervisor_on_wrench(&sup, &sp, clock_s(t_in, last_step));
            return -1;
        }
        if (frame.id != VI_JOINT_STATE_ID) return -1;
        vi_joint_state_msg js{};
        vi_sup_state_event e{clock_s(t_in, last_step), verdict == VI_OK, -1, VI_LIMIT_NONE, 0};
        if (verdict == VI_OK) {
            vi_joint_state_read(v, &js);
            int joint = -1, is_velocity = 0;
            if (vi_panda_state_check(js.Q, js.Qd, &joint, &is_velocity) != VI_OK) {
                e.bad_joint = joint;
                e.limit = vi_supervisor_limit(js.Q, js.Qd, joint, is_velocity);
            }
            e.plant_braked = (static_cast<unsigned>(js.PlantMode) & VI_JOINT_STATE_PLANT_MODE_BRAKED) != 0;
            e.t_s = clock_s(t_in, js.Step);
            if (!o.bus.lockstep && sup.last_state_s > 0) periods.add(t_in - sup.last_state_s);
        }
        const vi_sup_action action = vi_supervisor_on_state(&sup, &sp, &e);
        return action == VI_SUP_SKIP ? -1 : answer(js, t_in, action);
    }

    // The command for this state (the mode's step, or the safe command), then status and telemetry.
    int answer(const vi_joint_state_msg &js, double t_in, vi_sup_action action)
    {
        std::string error;
        // lock-step: a state repeated (the plant repeats its first one until a controller answers) gets the
        // same command again; the mode steps once per plant step, so a slow start changes nothing
        if (o.bus.lockstep && action == VI_SUP_ANSWER && js.Step == last_step && ctl.ready) {
            vi_can_frame cmd;
            int rc = vi_torque_command_pack(&last_tc, tc_counter++, &cmd);
            if (rc == VI_OK) rc = vi_can_send(&link, &cmd);
            if (rc != VI_OK) { std::fprintf(stderr, "varimp_ctrl: sending: %s\n", vi_strerror(rc)); return 1; }
            return -1;
        }
        if (action == VI_SUP_ANSWER) {
            std::memcpy(last_q, js.Q, sizeof last_q);
            std::memcpy(last_dq, js.Qd, sizeof last_dq);
            if (!ctl.ready && !ctl.init(js.Q, error)) { std::fprintf(stderr, "varimp_ctrl: %s\n", error.c_str()); return 1; }
        }
        if (!vi_supervisor_wrench_fresh(&sup, &sp, clock_s(t_in, js.Step))) O_f_h_N[0] = O_f_h_N[1] = O_f_h_N[2] = 0.0;  // dead-man
        lap(kAccept);
        std::memset(&tm, 0, sizeof tm);
        vi_torque_command_msg tc{};
        // the safe command: the mode's step on the last usable state, with the fault latched (it ramps to zero)
        if (ctl.ready) ctl.step(last_q, last_dq, O_f_h_N, sup.faults, tc.Tau, tm);
        std::memcpy(tm.q_rad, js.Q, sizeof tm.q_rad);  // telemetry shows the state as it came
        std::memcpy(tm.dq_rad_s, js.Qd, sizeof tm.dq_rad_s);
        tm.fault_bits |= static_cast<int32_t>(sup.faults);
        tm.bad_joint = static_cast<int8_t>(sup.bad_joint);
        tm.bad_limit = static_cast<int8_t>(sup.bad_limit);
        tc.StateStep = js.Step;
        tc.CmdMode = VI_TORQUE_COMMAND_CMD_MODE_TORQUE_OVER_GRAVITY;
        last_tc = tc;
        lap(kLaw);
        // the command and, when due, the heartbeat in one system call (its StepTime: the steps before this one)
        vi_can_frame out[2];
        int rc = vi_torque_command_pack(&tc, tc_counter++, &out[0]);
        const bool status_due = action == VI_SUP_SAFE || (o.bus.lockstep ? answered % 10 == 0 : vi_monotonic_s() - last_status_s >= 10e-3);
        if (rc == VI_OK && status_due) rc = pack_status(out[1]);
        if (rc == VI_OK) rc = vi_can_send_many(&link, out, status_due ? 2 : 1);
        const double step_us = std::isnan(t_in) ? kNaN : 1e6 * (vi_monotonic_s() - t_in);  // state in to command out (NaN: not timed)
        worst_us = step_us > worst_us ? step_us : worst_us;
        window_us = step_us > window_us ? step_us : window_us;
        vi_supervisor_step_done(&sup, &sp, step_us);
        if (rc != VI_OK) { std::fprintf(stderr, "varimp_ctrl: sending: %s\n", vi_strerror(rc)); return 1; }
        lap(kSend);
        if (lcm && publish(clock_s(t_in, js.Step), step_us, js.Step) != 0) { std::fprintf(stderr, "varimp_ctrl: publishing telemetry on LCM failed\n"); return 1; }
        lap(kTelemetry);
        if (js.Step != last_step && ++answered == 1)  // the start (waiting for the plant, init) is no step's cost
            for (double &p : phase_s) p = 0.0;
        idle_s_at_last_answer = phase_s[kIdle];
        last_step = js.Step;
        return -1;
    }

    // CtrlStatus: the controller's heartbeat and fault report, from the latest step
    int send_status()
    {
        vi_can_frame sf;
        const int r = pack_status(sf);
        return r == VI_OK ? vi_can_send(&link, &sf) : r;
    }

    int pack_status(vi_can_frame &sf)
    {
        vi_ctrl_status_msg cs{};
        cs.State = ctl.cfg.mode == CtrlMode::Door ? tm.state + 1 : VI_CTRL_STATUS_STATE_NONE;
        cs.Mode = static_cast<double>(ctl.cfg.mode);
        cs.Faults = static_cast<double>(static_cast<uint32_t>(tm.fault_bits) | sup.faults);
        cs.Status = tm.status_bits;
        cs.BadJoint = sup.bad_joint;
        cs.BadLimit = sup.bad_limit;
        cs.Overruns = sup.overruns > 65535 ? 65535.0 : static_cast<double>(sup.overruns);
        cs.TankEnergy = tm.tank_energy_J < 65.535 ? tm.tank_energy_J : 65.535;
        cs.StepTime = window_us < 65535 ? window_us : 65535;
        window_us = 0.0;
        last_status_s = vi_monotonic_s();
        return vi_ctrl_status_pack(&cs, cs_counter++, &sf);
    }

    int publish(double t_s, double step_us, double plant_step)
    {
        tm.utime_us = std::llround(1e6 * t_s);
        tm.seq = seq++;
        tm.plant_step = static_cast<int64_t>(plant_step);
        tm.step_time_us = static_cast<float>(step_us);
        tm.overruns = static_cast<int32_t>(sup.overruns);
        tm.can_rx_rejects = static_cast<int32_t>(rejected());
        const int n = varimp_telemetry_t_encode(tm_buf, 0, sizeof tm_buf, &tm);
        return n < 0 || lcm_publish(lcm, "VARIMP_TELEMETRY", tm_buf, static_cast<unsigned>(n)) != 0 ? -1 : 0;
    }

    // one JSON object on stdout (mode names are fixed identifiers; a non-finite number is null)
    void summary() const
    {
        char w[32], pm[32], ps[32], px[32], wall[32], tank[32];
        std::printf("{\"mode\": \"%s\", \"answered\": %ld, \"rejected\": %llu, \"overruns\": %llu, \"worst_step_us\": %s, "
                    "\"state_period_mean_us\": %s, \"state_period_std_us\": %s, \"state_period_max_us\": %s, "
                    "\"states_late_1p5ms\": %ld, \"wall_s\": %s, \"door_phase\": %d, \"tank_J\": %s, \"faults\": %u, "
                    "\"implausible_states\": %llu, \"bad_joint\": %d, \"bad_limit\": %d",
                    varimp::ctrl_mode_name(ctl.cfg.mode), answered, static_cast<unsigned long long>(rejected()),
                    static_cast<unsigned long long>(sup.overruns), vi_json_number(w, worst_us, 1),
                    vi_json_number(pm, 1e6 * periods.mean(), 2), vi_json_number(ps, 1e6 * periods.std_dev(), 2),
                    vi_json_number(px, 1e6 * periods.max_s(), 1), periods.late, vi_json_number(wall, vi_monotonic_s() - t0, 3),
                    static_cast<int>(ctl.door.task_s.phase), vi_json_number(tank, ctl.door.door_s.tank.T_J, 4), sup.faults,
                    static_cast<unsigned long long>(sup.implausible), sup.bad_joint, static_cast<int>(sup.bad_limit));
        static const char *const names[kPhases] = {"wait", "accept", "law", "send", "telemetry", "idle"};
        for (int ph = 0; o.profile && ph < kPhases; ++ph) {
            char us[32];
            const double s = ph == kIdle ? idle_s_at_last_answer : phase_s[ph];
            std::printf("%s\"%s\": %s", ph ? ", " : ", \"phase_us_per_step\": {", names[ph],
                        vi_json_number(us, answered > 1 ? 1e6 * s / static_cast<double>(answered - 1) : 0.0, 2));
        }
        std::printf("%s}\n", o.profile ? "}" : "");
    }
};

// LCM for telemetry (nullptr with --no-lcm); false after reporting why it cannot open
bool open_lcm(const Options &o, lcm_t *&lcm)
{
    lcm = nullptr;
    if (!o.use_lcm) return true;
    if ((lcm = lcm_create(nullptr))) return true;
    const char *url = std::getenv("LCM_DEFAULT_URL");
    std::fprintf(stderr, "varimp_ctrl: cannot open LCM at %s (udpm needs a multicast route; --no-lcm runs without telemetry)\n",
                 url ? url : "LCM's default URL");
    return false;
}

}  // namespace

int main(int argc, char **argv)
{
    static Options o;
    int rc = parse_options(argc, argv, o);
    if (rc >= 0) return rc;
    static Controller ctl;
    if ((rc = configure(o, ctl)) >= 0) return rc;
    lcm_t *lcm;
    if (!open_lcm(o, lcm)) return 1;
    if (o.bus.rt_prio > 0 && vi_realtime_enter("varimp_ctrl", o.bus.rt_prio) != 0) {
        if (lcm) lcm_destroy(lcm);
        return 1;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    vi_can_link link;
    if ((rc = vi_can_open_for(&link, o.bus.uri, "varimp_ctrl")) != 0) {
        if (lcm) lcm_destroy(lcm);
        return rc;
    }
    link.spin_us = vi_bus_spin_us(&o.bus);
    link.wait_in_read = o.bus.lockstep;  // one system call a wait instead of two (see vi_can_recv)
    static Loop loop(o, ctl, link, lcm);
    const int status = loop.run();
    vi_can_close(&link);
    if (lcm) lcm_destroy(lcm);
    loop.summary();
    return status;
}
