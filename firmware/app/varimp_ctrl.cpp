// varimp_ctrl: the fixed-step 1 kHz controller process. Every JointState k from the plant is answered by
// one TorqueCommand (StateStep = k) computed by the configured mode's pure step function (ctrl_modes);
// every rule of the protocol is the node's (ctrl_node.h) and every safety latch the supervisor's
// (supervisor.h): this program only reads a frame, hands it to the node and writes what the node answers.
// CtrlStatus goes out every 10 steps (lock-step) or 10 ms (real time, also while the plant is silent) and at
// once when a joint state is implausible; telemetry (varimp_telemetry_t) on LCM every step. Everything is
// allocated before the first state.
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include "app/ctrl_cli.hpp"
#include "varimp_telemetry_t.h"

extern "C" {
#include "core/ctrl_node.h"
#include "common/run_summary.h" /* the profiled phases */
#include "common/vi_error.h"
#include "common/vi_loop_stats.h"
#include "common/vi_realtime.h"
#include "io/auth_link.h"
#include "io/can_link.h"
}

namespace {

using varimp::Controller;

volatile sig_atomic_t running = 1;
void on_signal(int) { running = 0; }
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();  // not measured

// The bus side of the controller: read a frame, hand it to the node, write what it answers.
struct Loop {
    const varimp::CtrlOptions &o;
    Controller &ctl;
    vi_can_link &link;
    lcm_t *lcm;
    vi_frame_auth *auth;  // --auth-key: frames out with their tags, frames in by their tags (NULL: without)
    vi_ctrl_node node{};
    uint8_t tc_counter = 0, cs_counter = 0;
    double t0 = 0.0;
    uint8_t tm_buf[8192] = {0};
    // wall time per phase (the summary's phase_us_per_step), summed after the first answer; idle: waits that
    // ended without a frame, up to the last answered state (the --idle-exit-s at the end is no step's cost)
    vi_loop_profile prof{};
    double idle_s_at_last_answer = 0.0;
    void lap(int phase)  // a clock read: a system call in UML, so only with --profile
    {
        if (o.profile) vi_loop_profile_lap(&prof, phase, vi_monotonic_s());
    }

    Loop(const varimp::CtrlOptions &opt, Controller &c, vi_can_link &l, lcm_t *lc, vi_frame_auth *a)
        : o(opt), ctl(c), link(l), lcm(lc), auth(a)
    {
        const vi_ctrl_node_params p = varimp::ctrl_node_params(o, ctl);
        vi_ctrl_node_init(&node, &p, ctl.as_mode());
        node.rx.auth = auth;
    }

    // one wait for a frame [us]: real time 5 us (the heartbeat and staleness are due between frames); lock-step
    // --idle-exit-s (2 s without it), so that a wait that ends empty is the idle exit
    int64_t wait_us() const
    {
        return o.bus.lockstep ? static_cast<int64_t>(1e6 * (o.idle_exit_s > 0 ? o.idle_exit_s : 2.0)) : 5;
    }
    // the wall clock where the node's rules need it (lock-step: its clock is the plant's steps)
    double now_s() const { return o.bus.lockstep ? kNaN : vi_monotonic_s(); }
    int fail(const char *what, int rc)
    {
        std::fprintf(stderr, "varimp_ctrl: %s: %s\n", what, vi_strerror(rc));
        return 1;
    }

    // 0 on a clean end, 1 after reporting a link or LCM failure
    int run()
    {
        vi_loop_profile_init(&prof, o.profile, t0 = vi_monotonic_s());
        while (running && (o.max_steps < 0 || node.answered < o.max_steps) &&
               (o.bus.duration_s < 0 || vi_monotonic_s() - t0 < o.bus.duration_s)) {
            vi_can_frame frame;
            const int got = vi_can_recv(&link, &frame, wait_us());
            lap(got > 0 ? VI_CTRL_PHASE_WAIT : VI_CTRL_PHASE_IDLE);
            if (got < 0) {
                std::fprintf(stderr, "varimp_ctrl: receiving: %s (%s)\n", vi_strerror(got), std::strerror(errno));
                return 1;
            }
            const int rc = got == 0 ? idle() : on_frame(frame);
            lap(VI_CTRL_PHASE_ACCEPT);  // what is left of this frame's handling: its checks
            if (rc != -1) return rc;
        }
        return 0;
    }

    // No frame: the heartbeat, the idle exit. -1 to go on, else the exit code.
    int idle()
    {
        const int what = vi_ctrl_node_idle(&node, now_s());
        if ((what & VI_CTRL_IDLE_STATUS) && (!auth || auth->has_session)) {  // no tag without the plant's session
            vi_can_frame sf;
            int rc = pack_status(&sf);
            if ((rc = rc != VI_OK ? rc : vi_can_send_sealed(&link, auth, &sf, 1)) != VI_OK) return fail("sending", rc);
        }
        return what & VI_CTRL_IDLE_EXIT ? 0 : -1;
    }

    int on_frame(const vi_can_frame &frame)
    {
        const double t_in = vi_ctrl_node_times(&node, frame.id) ? vi_monotonic_s() : kNaN;
        switch (vi_ctrl_node_on_frame(&node, &frame, t_in)) {
        case VI_CTRL_NONE: return node.answered == 0 && auth ? varimp::ctrl_auth_at_start(*auth) : -1;
        case VI_CTRL_REPEAT: return send_command(false);
        case VI_CTRL_COMMAND: return answer(t_in);
        case VI_CTRL_FAILED: break;
        }
        std::fprintf(stderr, "varimp_ctrl: %s\n", ctl.init_error.c_str());
        return 1;
    }

    int pack_status(vi_can_frame *out)
    {
        vi_ctrl_status_msg cs;
        vi_ctrl_node_status(&node, now_s(), &cs);
        return vi_ctrl_status_pack(&cs, cs_counter++, out);
    }

    // The node's command (with the status when it is due) in one system call: -1 to go on, else the exit code.
    int send_command(bool with_status)
    {
        vi_can_frame out[2];
        int n = 1, rc = vi_torque_command_pack(&node.tc, tc_counter++, &out[0]);
        if (rc == VI_OK && with_status && vi_ctrl_node_status_due(&node, now_s())) rc = pack_status(&out[n++]);
        if (rc == VI_OK) rc = vi_can_send_sealed(&link, auth, out, n);
        return rc == VI_OK ? -1 : fail("sending", rc);
    }

    // A new command: sent, timed, then telemetry.
    int answer(double t_in)
    {
        lap(VI_CTRL_PHASE_LAW);
        const int rc = send_command(true);
        const double step_us = std::isnan(t_in) ? kNaN : 1e6 * (vi_monotonic_s() - t_in);  // state in to command out
        const bool first = vi_ctrl_node_sent(&node, step_us);
        if (rc != -1) return rc;
        lap(VI_CTRL_PHASE_SEND);
        if (lcm && publish() != 0) {
            std::fprintf(stderr, "varimp_ctrl: publishing telemetry on LCM failed\n");
            return 1;
        }
        lap(VI_CTRL_PHASE_TELEMETRY);
        if (first && o.profile)
            vi_loop_profile_reset(&prof, vi_monotonic_s());  // the start (waiting, init) is no step's cost
        idle_s_at_last_answer = prof.phase_s[VI_CTRL_PHASE_IDLE];
        return -1;
    }

    int publish()
    {
        const int n = varimp_telemetry_t_encode(tm_buf, 0, sizeof tm_buf, &node.tm);
        return n < 0 || lcm_publish(lcm, "VARIMP_TELEMETRY", tm_buf, static_cast<unsigned>(n)) != 0 ? -1 : 0;
    }

    void summary() const
    {
        varimp::print_ctrl_summary(ctl, node, link, prof, idle_s_at_last_answer, vi_monotonic_s() - t0, o.profile);
    }
};

}  // namespace

int main(int argc, char **argv)
{
    static varimp::CtrlOptions o;
    int rc = varimp::parse_ctrl_options(argc, argv, o);
    if (rc >= 0) return rc;
    static Controller ctl;
    if ((rc = varimp::configure_ctrl(o, ctl)) >= 0) return rc;
    vi_frame_auth *auth = varimp::open_ctrl_auth(o, rc);
    if (rc >= 0) return rc;
    lcm_t *lcm;
    if (!varimp::open_ctrl_lcm(o, lcm)) return 1;
    vi_can_link link;
    if ((rc = varimp::open_ctrl_link(o, link)) != 0) {
        if (lcm) lcm_destroy(lcm);
        return rc;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    static Loop loop(o, ctl, link, lcm, auth);
    const int status = loop.run();
    loop.summary();  // with the link's counts: before it closes
    vi_can_close(&link);
    if (lcm) lcm_destroy(lcm);
    return status;
}
