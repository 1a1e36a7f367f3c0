// varimp_plant: the simulated Panda. For now it joins the bus and exchanges status heartbeats with the
// controller (PlantStatus out every 10 ms, CtrlStatus in), and checks a URDF with --urdf the way the
// plant loads it (sim_plant/arm_model.hpp); the scenes and the CAN step loop come with the plant issue.
#include <getopt.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <ode/ode.h>
#include <string>

#include "arm_model.hpp"

#include "app/heartbeat.h"
#include "common/vi_args.h"
#include "common/vi_error.h"

namespace {

volatile sig_atomic_t running = 1;
void on_signal(int) { running = 0; }

void usage(FILE *out)
{
    std::fprintf(out,
                 "usage: varimp_plant --can URI [--duration-s S]\n"
                 "       varimp_plant --urdf FILE\n"
                 "  --can URI         CAN link: %s\n"
                 "  --duration-s S    stop after S seconds (default: run until SIGINT/SIGTERM)\n"
                 "  --urdf FILE       load FILE as the plant would (urdfdom; serial chain, limits, inertias, TCP\n"
                 "                    link 'panda_tcp'), print the arm it describes, exit\n",
                 vi_can_uri_help());
}

int check_urdf(const char *path, const char *tcp_link)
{
    varimp::ArmModel arm;
    std::string error;
    if (!varimp::load_arm(path, tcp_link, arm, error)) {
        std::fprintf(stderr, "varimp_plant: %s\n", error.c_str());
        return 1;
    }
    double mass = 0.0;
    for (int i = 0; i < arm.dof; ++i) mass += arm.link[i].mass_kg;
    std::printf("{\"urdf\": \"%s\", \"dof\": %d, \"moving_mass_kg\": %.6f, \"joints\": [", path, arm.dof, mass);
    for (int i = 0; i < arm.dof; ++i) std::printf("%s\"%s\"", i ? ", " : "", arm.joint_name[i].c_str());
    std::printf("]}\n");
    return 0;
}

}  // namespace

int main(int argc, char **argv)
{
    static const option options[] = {{"can", required_argument, nullptr, 'c'},
                                     {"duration-s", required_argument, nullptr, 'd'},
                                     {"urdf", required_argument, nullptr, 'u'},
                                     {"help", no_argument, nullptr, 'h'},
                                     {nullptr, 0, nullptr, 0}};
    const char *uri = nullptr, *urdf_path = nullptr;
    double duration_s = -1.0;
    int c;
    while ((c = getopt_long(argc, argv, "h", options, nullptr)) != -1) {
        switch (c) {
        case 'c': uri = optarg; break;
        case 'u': urdf_path = optarg; break;
        case 'd':
            if (vi_parse_double("varimp_plant", "--duration-s", optarg, 1e-3, 1e6, &duration_s)) return 2;
            break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc || (!uri && !urdf_path)) { usage(stderr); return 2; }
    if (urdf_path) return check_urdf(urdf_path, "panda_tcp");

    if (!dInitODE2(0)) {
        std::fprintf(stderr, "varimp_plant: ODE failed to initialise\n");
        return 1;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    vi_can_link link;
    int rc = vi_can_open(&link, uri);
    if (rc != VI_OK) {
        std::fprintf(stderr, "varimp_plant: cannot open --can %s: %s%s\n", uri,
                     rc == VI_E_SYS ? "" : "unknown URI form, expected ",
                     rc == VI_E_SYS ? std::strerror(errno) : vi_can_uri_help());
        dCloseODE();
        return rc == VI_E_ARG ? 2 : 1;
    }
    // PlantStatus: Crc, Counter, State (0 init), Faults, Step, CmdAge [ms]
    const double status[6] = {0, 0, 0, 0, 0, 0};
    vi_heartbeat_result r;
    rc = vi_heartbeat_run(&link, "PlantStatus", status, "CtrlStatus", 10000,
                          duration_s < 0 ? -1 : static_cast<int64_t>(duration_s * 1e6), &running, &r);
    vi_can_close(&link);
    dCloseODE();
    if (rc != VI_OK) {
        std::fprintf(stderr, "varimp_plant: link %s failed: %s (%s)\n", uri, vi_strerror(rc), std::strerror(errno));
        return 1;
    }
    std::printf("{\"sent\": %llu, \"peer_accepted\": %llu}\n", static_cast<unsigned long long>(r.sent),
                static_cast<unsigned long long>(r.peer_accepted));
    return 0;
}
