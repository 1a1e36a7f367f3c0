/* varimp_ctrl: the controller process. For now it joins the bus and exchanges status heartbeats with the
 * plant (CtrlStatus out every 10 ms, PlantStatus in); the 1 kHz control loop comes with the control laws. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/heartbeat.h"
#include "common/vi_args.h"
#include "common/vi_error.h"

static volatile sig_atomic_t running = 1;
static void on_signal(int sig) { (void)sig; running = 0; }

static void usage(FILE *out)
{
    fprintf(out,
            "usage: varimp_ctrl --can URI [--duration-s S]\n"
            "  --can URI         CAN link: %s\n"
            "  --duration-s S    stop after S seconds (default: run until SIGINT/SIGTERM)\n"
            "Sends CtrlStatus every 10 ms, counts the plant's PlantStatus frames, prints a JSON summary.\n",
            vi_can_uri_help());
}

int main(int argc, char **argv)
{
    static const struct option options[] = {{"can", required_argument, NULL, 'c'},
                                            {"duration-s", required_argument, NULL, 'd'},
                                            {"help", no_argument, NULL, 'h'},
                                            {NULL, 0, NULL, 0}};
    const char *uri = NULL;
    double duration_s = -1.0;
    int c;
    while ((c = getopt_long(argc, argv, "h", options, NULL)) != -1) {
        switch (c) {
        case 'c': uri = optarg; break;
        case 'd':
            if (vi_parse_double("varimp_ctrl", "--duration-s", optarg, 1e-3, 1e6, &duration_s)) return 2;
            break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (!uri || optind != argc) { usage(stderr); return 2; }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);

    vi_can_link link;
    int rc = vi_can_open(&link, uri);
    if (rc != VI_OK) {
        fprintf(stderr, "varimp_ctrl: cannot open --can %s: %s%s\n", uri,
                rc == VI_E_SYS ? "" : "unknown URI form, expected ", rc == VI_E_SYS ? strerror(errno) : vi_can_uri_help());
        return rc == VI_E_ARG ? 2 : 1;
    }
    /* CtrlStatus: Crc, Counter, State, Mode, Faults, Overruns, TankEnergy [J], StepTime [us] */
    const double status[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    vi_heartbeat_result r;
    rc = vi_heartbeat_run(&link, "CtrlStatus", status, "PlantStatus", 10000,
                          duration_s < 0 ? -1 : (int64_t)(duration_s * 1e6), &running, &r);
    vi_can_close(&link);
    if (rc != VI_OK) {
        fprintf(stderr, "varimp_ctrl: link %s failed: %s (%s)\n", uri, vi_strerror(rc), strerror(errno));
        return 1;
    }
    printf("{\"sent\": %llu, \"peer_accepted\": %llu, \"rejected\": %llu}\n", (unsigned long long)r.sent,
           (unsigned long long)r.peer_accepted,
           (unsigned long long)(r.rx.unknown_id + r.rx.bad_length + r.rx.bad_crc + r.rx.bad_counter));
    return 0;
}
