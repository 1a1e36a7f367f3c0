/* varimp_ctrl: the controller process. Until the control modes land (issue 6) it runs a trivial joint-
 * damping law on the bus: for every accepted JointState k it sends TorqueCommand tau = offset - B dq answering k
 * (StateStep = k), on top of the plant's gravity compensation, and CtrlStatus every 10 states. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/vi_args.h"
#include "common/vi_error.h"
#include "io/can_link.h"
#include "protocol/frame_codec.h"
#include "protocol/signal_map.h"

static volatile sig_atomic_t running = 1;
static void on_signal(int sig) { (void)sig; running = 0; }

enum { DOF = 7 };

static void usage(FILE *out)
{
    fprintf(out,
            "usage: varimp_ctrl --can URI [--damping NMS_RAD] [--steps N] [--duration-s S]\n"
            "  --can URI           CAN link: %s\n"
            "  --damping B         joint damping [Nms/rad] on joints 1-4, B/5 on 5-7 (default 5)\n"
            "  --steps N           stop after answering N distinct joint states (default: no limit)\n"
            "  --duration-s S      stop after S seconds of wall time (default: no limit)\n"
            "  --idle-exit-s S     stop when no joint state came for S seconds after the first (default: wait)\n"
            "  --offset J:NM       add a constant torque NM [Nm] on joint J (1..7), repeatable (default: none)\n"
            "Answers every JointState k with TorqueCommand tau = -B dq, StateStep = k (lock-step or real time:\n"
            "the plant decides). Prints a JSON summary at the end.\n",
            vi_can_uri_help());
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    static const struct option options[] = {{"can", required_argument, NULL, 'c'},
                                            {"damping", required_argument, NULL, 'b'},
                                            {"steps", required_argument, NULL, 'n'},
                                            {"duration-s", required_argument, NULL, 'd'},
                                            {"idle-exit-s", required_argument, NULL, 'i'},
                                            {"offset", required_argument, NULL, 'o'},
                                            {"help", no_argument, NULL, 'h'},
                                            {NULL, 0, NULL, 0}};
    const char *uri = NULL;
    double damping = 5.0, duration_s = -1.0, idle_exit_s = -1.0;
    double offset_Nm[DOF] = {0};
    long max_steps = -1;
    int c;
    while ((c = getopt_long(argc, argv, "h", options, NULL)) != -1) {
        switch (c) {
        case 'c': uri = optarg; break;
        case 'b': if (vi_parse_double("varimp_ctrl", "--damping", optarg, 0.0, 100.0, &damping)) return 2; break;
        case 'n': if (vi_parse_long("varimp_ctrl", "--steps", optarg, 1, 1000000000L, &max_steps)) return 2; break;
        case 'd': if (vi_parse_double("varimp_ctrl", "--duration-s", optarg, 1e-3, 1e6, &duration_s)) return 2; break;
        case 'i': if (vi_parse_double("varimp_ctrl", "--idle-exit-s", optarg, 1e-3, 1e6, &idle_exit_s)) return 2; break;
        case 'o': {
            char *colon = strchr(optarg, ':');
            long joint;
            double nm;
            if (!colon) { fprintf(stderr, "varimp_ctrl: --offset must be JOINT:NM, e.g. 1:2.5, got '%s'\n", optarg); return 2; }
            *colon = '\0';
            if (vi_parse_long("varimp_ctrl", "--offset joint", optarg, 1, DOF, &joint) ||
                vi_parse_double("varimp_ctrl", "--offset torque", colon + 1, -87.0, 87.0, &nm))
                return 2;
            offset_Nm[joint - 1] = nm;
            break;
        }
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (!uri || optind != argc) { usage(stderr); return 2; }
    const vi_dbc_message *js = vi_dbc_find_name("JointState"), *tc = vi_dbc_find_name("TorqueCommand"),
                         *cs = vi_dbc_find_name("CtrlStatus");
    int qd[DOF], tau[DOF];
    if (!js || !tc || !cs || vi_signal_series(js, "Qd", DOF, qd) || vi_signal_series(tc, "Tau", DOF, tau)) {
        fprintf(stderr, "varimp_ctrl: the DBC lacks JointState/TorqueCommand/CtrlStatus signals\n");
        return 1;
    }
    const int js_step = vi_dbc_signal_index(js, "Step"), tc_step = vi_dbc_signal_index(tc, "StateStep"),
              tc_mode = vi_dbc_signal_index(tc, "CmdMode");
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);

    vi_can_link link;
    int rc = vi_can_open(&link, uri);
    if (rc != VI_OK) {
        fprintf(stderr, "varimp_ctrl: cannot open --can %s: %s%s\n", uri, rc == VI_E_SYS ? "" : "unknown URI form, expected ",
                rc == VI_E_SYS ? strerror(errno) : vi_can_uri_help());
        return rc == VI_E_ARG ? 2 : 1;
    }
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    uint8_t tc_counter = 0, cs_counter = 0;
    long answered = 0;          /* distinct joint states answered */
    double last_step = -1.0;    /* a repeated state (the plant's startup repeat) is answered, not counted */
    const double t0 = now_s();
    double last_state_s = -1.0;
    int status = 0;
    while (running && (max_steps < 0 || answered < max_steps) && (duration_s < 0 || now_s() - t0 < duration_s)) {
        vi_can_frame f;
        const int got = vi_can_recv(&link, &f, 100000);
        if (got < 0) { fprintf(stderr, "varimp_ctrl: receiving: %s (%s)\n", vi_strerror(got), strerror(errno)); status = 1; break; }
        if (got == 0) {
            if (idle_exit_s > 0 && last_state_s > 0 && now_s() - last_state_s > idle_exit_s) break;
            continue;
        }
        const vi_dbc_message *m;
        double v[VI_DBC_MAX_SIGNALS];
        if (vi_frame_accept(&rx, &f, &m, v) != VI_OK || m != js) continue;
        last_state_s = now_s();
        double out[VI_DBC_MAX_SIGNALS] = {0};
        for (int i = 0; i < DOF; ++i) out[tau[i]] = offset_Nm[i] - (i < 4 ? damping : damping / 5.0) * v[qd[i]];
        out[tc_step] = v[js_step];
        out[tc_mode] = 1;
        vi_can_frame cmd;
        rc = vi_frame_pack(tc, out, tc_counter++, &cmd);
        if (rc == VI_OK) rc = vi_can_send(&link, &cmd);
        if (rc == VI_OK && answered % 10 == 0) {
            const double st[VI_DBC_MAX_SIGNALS] = {0};
            vi_can_frame sf;
            rc = vi_frame_pack(cs, st, cs_counter++, &sf);
            if (rc == VI_OK) rc = vi_can_send(&link, &sf);
        }
        if (rc != VI_OK) { fprintf(stderr, "varimp_ctrl: sending: %s\n", vi_strerror(rc)); status = 1; break; }
        if (v[js_step] != last_step) answered++;
        last_step = v[js_step];
    }
    vi_can_close(&link);
    printf("{\"answered\": %llu, \"rejected\": %llu}\n", (unsigned long long)answered,
           (unsigned long long)(rx.stats.unknown_id + rx.stats.bad_length + rx.stats.bad_crc + rx.stats.bad_counter));
    return status;
}
