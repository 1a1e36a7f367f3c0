#include "app/ctrl_cli.hpp"

#include <getopt.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "app/ctrl_config.hpp"
#include "io/link_counts.hpp"

extern "C" {
#include "common/run_summary.h"
#include "common/vi_error.h"
#include "common/vi_realtime.h"
#include "io/auth_link.h"
#include "io/can_link.h"
#include "protocol/frame_auth.h"
}

namespace varimp {
namespace {

void usage(FILE *out)
{
    std::fprintf(
        out,
        "usage: varimp_ctrl --can URI [--config FILE.toml] [--lockstep] [--steps N] [--duration-s S]\n"
        "                   [--idle-exit-s S] [--no-lcm] [--damping NMS_RAD] [--offset J:NM ...]\n"
        "                   [--spin-us US] [--profile] [--rt PRIO] [--auth-key FILE]\n"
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
        "  --auth-key FILE     authenticated frames: every frame followed by its AES-128-CMAC tag, every frame\n"
        "                      taken only by its tag (FILE: 16 bytes, owner-only; make one with varimp-keygen);\n"
        "                      the session is the plant's, taken from its first authentic joint state\n"
        "  --damping B, --offset J:NM   diagnostic mode damping: tau = offset - B dq (joints 5-7: B/5)\n"
        "Prints a JSON summary at the end.\n",
        vi_can_uri_help());
}

// --offset J:NM
bool parse_offset(char *arg, CtrlOptions &o)
{
    char *colon = std::strchr(arg, ':');
    long joint;
    double nm;
    if (!colon) {
        std::fprintf(stderr, "varimp_ctrl: --offset must be JOINT:NM, e.g. 1:2.5, got '%s'\n", arg);
        return false;
    }
    *colon = '\0';
    if (vi_parse_long("varimp_ctrl", "--offset joint", arg, 1, VI_PANDA_DOF, &joint) ||
        vi_parse_double("varimp_ctrl", "--offset torque", colon + 1, -87.0, 87.0, &nm))
        return false;
    o.offset[joint - 1] = nm;
    return true;
}

}  // namespace

int parse_ctrl_options(int argc, char **argv, CtrlOptions &o)
{
    static const option options[] = {VI_BUS_LONG_OPTIONS,
                                     {"config", required_argument, nullptr, 'f'},
                                     {"config-help", no_argument, nullptr, 'H'},
                                     {"steps", required_argument, nullptr, 'n'},
                                     {"idle-exit-s", required_argument, nullptr, 'i'},
                                     {"no-lcm", no_argument, nullptr, 'L'},
                                     {"profile", no_argument, nullptr, 'p'},
                                     {"damping", required_argument, nullptr, 'b'},
                                     {"offset", required_argument, nullptr, 'o'},
                                     {nullptr, 0, nullptr, 0}};
    int c;
    while ((c = vi_next_option(argc, argv, options, "varimp_ctrl", &o.bus)) != -1) {
        switch (c) {
        case 'f': o.config_path = optarg; break;
        case 'k': o.check_only = true; break;
        case 'H': std::fputs(ctrl_config_help().c_str(), stdout); return 0;
        case 'n':
            if (vi_parse_long("varimp_ctrl", "--steps", optarg, 1, 1000000000L, &o.max_steps)) return 2;
            break;
        case 'i':
            if (vi_parse_double("varimp_ctrl", "--idle-exit-s", optarg, 1e-3, 1e6, &o.idle_exit_s)) return 2;
            break;
        case 'L': o.use_lcm = false; break;
        case 'p': o.profile = true; break;
        case 'b':
            if (vi_parse_double("varimp_ctrl", "--damping", optarg, 0.0, 100.0, &o.damping)) return 2;
            o.damping_flags = true;
            break;
        case 'o':
            if (!parse_offset(optarg, o)) return 2;
            o.damping_flags = true;
            break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (!o.check_only && (!o.bus.uri || optind != argc)) {
        usage(stderr);
        return 2;
    }
    return -1;
}

int configure_ctrl(const CtrlOptions &o, Controller &ctl)
{
    std::string error;
    if (o.config_path && !load_ctrl_config(o.config_path, ctl.cfg, error)) {
        std::fprintf(stderr, "varimp_ctrl: %s\n", error.c_str());
        return 1;
    }
    if (o.check_only) {
        if (!o.config_path) {
            std::fprintf(stderr, "varimp_ctrl: --check needs --config FILE\n");
            return 2;
        }
        std::fputs(ctrl_config_toml(ctl.cfg).c_str(), stdout);
        return 0;
    }
    if (o.damping_flags) {
        if (o.config_path && ctl.cfg.mode != CtrlMode::Damping) {
            std::fprintf(
                stderr,
                "varimp_ctrl: --damping/--offset select the diagnostic mode; %s sets controller.mode = \"%s\"\n",
                o.config_path, ctrl_mode_name(ctl.cfg.mode));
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

bool open_ctrl_lcm(const CtrlOptions &o, lcm_t *&lcm)
{
    lcm = nullptr;
    if (!o.use_lcm) return true;
    if ((lcm = lcm_create(nullptr))) return true;
    const char *url = std::getenv("LCM_DEFAULT_URL");
    std::fprintf(stderr,
                 "varimp_ctrl: cannot open LCM at %s (udpm needs a multicast route; --no-lcm runs without telemetry)\n",
                 url ? url : "LCM's default URL");
    return false;
}

vi_ctrl_node_params ctrl_node_params(const CtrlOptions &o, const Controller &ctl)
{
    vi_ctrl_node_params p{};
    p.sup = ctl.cfg.supervisor;
    p.sup.lockstep = o.bus.lockstep;
    p.status_mode = static_cast<int>(ctl.cfg.mode);
    p.door = ctl.cfg.mode == CtrlMode::Door;
    p.idle_exit_s = o.idle_exit_s;
    p.arm = ctl.cfg.arm;
    return p;
}

vi_frame_auth *open_ctrl_auth(const CtrlOptions &o, int &rc)
{
    static vi_frame_auth auth;  // the key's context
    rc = -1;
    if (!o.bus.auth_key) return nullptr;
    const int status = vi_auth_open_for(&auth, o.bus.auth_key, VI_AUTH_ADOPT_SESSION, "varimp_ctrl");
    if (status != 0) rc = status;
    return status == 0 ? &auth : nullptr;
}

int open_ctrl_link(const CtrlOptions &o, vi_can_link &link)
{
    if (o.bus.rt_prio > 0 && vi_realtime_enter("varimp_ctrl", o.bus.rt_prio) != 0) return 1;
    int rc = vi_can_open_for(&link, o.bus.uri, "varimp_ctrl");
    if (rc == 0 && o.bus.lockstep && (rc = vi_can_lockstep_check(&link, "varimp_ctrl")) != 0) vi_can_close(&link);
    link.spin_us = vi_bus_spin_us(&o.bus);
    link.wait_in_read = o.bus.lockstep;  // one system call a wait instead of two (see vi_can_recv)
    return rc;
}

int ctrl_auth_at_start(const vi_frame_auth &auth)
{
    const vi_frame_auth_stats &s = auth.stats;
    if (s.bad_mac + s.overwritten < 20) return -1;
    switch (vi_frame_auth_start_verdict(&auth)) {
    case VI_E_AUTH:
        std::fprintf(stderr,
                     "varimp_ctrl: %llu frames failed authentication and none passed: the plant's --auth-key differs "
                     "from this one\n",
                     static_cast<unsigned long long>(s.bad_mac));
        return 1;
    case VI_E_PENDING:
        std::fprintf(stderr,
                     "varimp_ctrl: %llu frames came without authentication tags: the plant runs without --auth-key\n",
                     static_cast<unsigned long long>(s.overwritten));
        return 1;
    default: return -1;
    }
}

void print_ctrl_summary(const Controller &ctl, const vi_ctrl_node &node, const vi_can_link &link,
                        const vi_loop_profile &prof, double idle_s, double wall_s, bool profiled)
{
    const vi_supervisor_state &sup = node.sup;
    const vi_loop_periods &T = node.periods;
    vi_ctrl_summary s{};
    s.mode = ctrl_mode_name(ctl.cfg.mode);
    s.answered = node.answered;
    s.rejected = static_cast<long long>(vi_ctrl_node_rejected(&node));
    s.overruns = static_cast<long long>(sup.overruns);
    s.worst_step_us = node.worst_us;
    s.state_period_mean_us = 1e6 * vi_loop_periods_mean_s(&T);
    s.state_period_std_us = 1e6 * vi_loop_periods_std_s(&T);
    s.state_period_max_us = 1e6 * vi_loop_periods_max_s(&T);
    s.states_late_1p5ms = T.late;
    s.wall_s = wall_s;
    s.door_phase = static_cast<int>(ctl.door.task_s.phase);
    s.tank_J = ctl.door.door_s.tank.T_J;
    s.faults = sup.faults;
    s.implausible_states = static_cast<long long>(sup.implausible);
    s.bad_joint = sup.bad_joint;
    s.bad_limit = static_cast<int>(sup.bad_limit);
    put_link_counts(s, node.rx.auth ? &node.rx.auth->stats : nullptr, link.fault ? &link.fault->stats : nullptr);
    s.has_phase_us_per_step = profiled;
    const double per_step = node.answered > 1 ? 1e6 / static_cast<double>(node.answered - 1) : 0.0;
    for (int ph = 0; ph < VI_CTRL_PHASE_COUNT; ++ph)
        s.phase_us_per_step[ph] = per_step * (ph == VI_CTRL_PHASE_IDLE ? idle_s : prof.phase_s[ph]);
    vi_ctrl_summary_write(stdout, &s);
}

}  // namespace varimp
