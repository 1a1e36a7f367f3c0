// varimp_plant: the simulated Panda on the CAN bus (sim_plant/bus/plant_loop.hpp): the arm from the URDF in ODE or
// MuJoCo, gravity compensated as the real robot is, lock-step or real-time clock, watchdog brake, the scene of a TOML
// file (door, virtual fields, carving and grinding contact, the human operator), LCM ground truth.
#include <getopt.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <string>

#include <unistd.h>

#include "arm_model.hpp"
#include "plant_body.hpp"
#include "plant_loop.hpp"
#include "io/link_counts.hpp"

#include "common/run_summary.h"
#include "common/vi_args.h"
#include "common/vi_error.h"
#include "common/vi_realtime.h"
#include "io/auth_link.h"

namespace {

volatile sig_atomic_t running = 1;

// The Panda's URDF where the build and the install both put it: PREFIX/share/varimp/models/panda.urdf for
// PREFIX/bin/varimp_plant (build/ mirrors that layout), found from this program's own path, so an installed
// or moved tree works without a path compiled in.
std::string default_urdf()
{
    char exe[4096];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) return "share/varimp/models/panda.urdf";
    std::string dir(exe, static_cast<size_t>(n));
    dir = dir.substr(0, dir.rfind('/'));  // PREFIX/bin
    return dir.substr(0, dir.rfind('/')) + "/share/varimp/models/panda.urdf";
}
void on_signal(int) { running = 0; }

void usage(FILE *out)
{
    std::fprintf(
        out,
        "usage: varimp_plant --can URI [--scene FILE] [--engine ode|mujoco] [--lockstep] [--duration-s S]\n"
        "                    [--lcm URL] [--urdf FILE] [--practice-out FILE] [--watchdog-ms MS] [--lockstep-wait-ms "
        "MS]\n"
        "                    [--startup-wait-s S] [--pace FACTOR]\n"
        "                    [--spin-us US] [--profile] [--rt PRIO] [--auth-key FILE]\n"
        "       varimp_plant --scene FILE --check    varimp_plant --scene-help    varimp_plant --version\n"
        "       varimp_plant --urdf FILE            (check a URDF and exit)\n"
        "  --can URI         CAN link: %s\n"
        "  --lockstep        wait for the command of each state before stepping (default: real time, 1 kHz)\n"
        "  --duration-s S    simulated time to run (default: the scene's duration_s, 10)\n"
        "  --lcm URL         publish the ground truth (varimp_ground_truth_t, channel VARIMP_GROUND_TRUTH)\n"
        "                    every step, e.g. udpm://239.255.76.67:7667?ttl=0 (default: off)\n"
        "  --scene FILE      the world around the robot (TOML; default: an empty scene, defaults below)\n"
        "  --engine E        the physics under the scene: ode (default) or mujoco%s\n"
        "  --engine-xml      with --engine mujoco: print the MJCF the engine builds for the scene and exit\n"
        "  --check           with --scene: validate it, print the resolved scene as TOML and exit\n"
        "  --scene-help      print every scene key with its default, range and unit, and exit\n"
        "  --rt PRIO         real-time: mlockall and SCHED_FIFO at PRIO (1..99; needs root or CAP_SYS_NICE)\n"
        "  --practice-out F  (operator model) after the run, write the feedforward this trial taught the\n"
        "                    operator to F (CSV; the scene key human.feedforward_file of its next trial)\n"
        "  --profile         time each phase of a step (sense, send, wait, ground truth, physics) and print\n"
        "                    the means in the summary (phase_us_per_step; costs a clock read per phase)\n"
        "  --spin-us US      poll the bus for US microseconds before sleeping in a wait (default: 200 in\n"
        "                    lock-step on more than one CPU, else 0)\n"
        "  --auth-key FILE   authenticated frames: every frame followed by its AES-128-CMAC tag, every frame\n"
        "                    taken only by its tag (FILE: 16 bytes, owner-only; make one with varimp-keygen);\n"
        "                    the plant draws the session. Every node on the bus needs the same key\n"
        "  --urdf FILE       the robot (default: share/varimp/models/panda.urdf beside this program's bin/,\n"
        "                    here %s); alone: load it as the plant would\n"
        "                    (urdfdom; serial chain, limits, inertias, TCP link 'panda_tcp'), print it, exit\n"
        "The arm starts at rest at the scene's arm.q0_rad (default (0, -0.3, 0, -2.2, 0, 1.9, 0.785) rad), gravity "
        "compensated.\n"
        "Braked by the watchdog or an EmergencyStop, it recovers on an EmergencyStop frame with Active = 0.\n"
        "Prints a JSON summary at the end.\n",
        vi_can_uri_help(), varimp::have_mujoco() ? "" : " (not in this build)", default_urdf().c_str());
    std::fprintf(out, "The plant's own parameters (tools/varimp_tools/declared/plant.toml):\n");
    for (const vi_plant_param_info &p : VI_PLANT_PARAM_INFO) {
        std::fprintf(out, "  --%-17s %s\n%20s[%s] %g .. %g, ", p.flag, p.help, "", p.unit, p.min, p.max);
        if (p.unset)
            std::fprintf(out, "unset: %s\n", p.unset);
        else
            std::fprintf(out, "default %g\n", p.def);
    }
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

// --engine-xml: the world the MuJoCo engine builds for the scene, as MJCF
int print_engine_xml(const varimp::ArmModel &arm, const varimp::PlantConfig &cfg)
{
    std::string error = "needs --engine mujoco";
    varimp::PlantBody body(arm, cfg.scene, cfg.dt_s, cfg.engine);
    if (cfg.engine != varimp::EngineKind::Mujoco || !body.init(false, error)) {
        std::fprintf(stderr, "varimp_plant: --engine-xml: %s\n", error.c_str());
        return 2;
    }
    std::fputs(body.sim->model_xml().c_str(), stdout);
    return 0;
}

struct Options {
    vi_bus_options bus{nullptr, 0,  -1.0,
                       0,       -1, nullptr};  // --can, --lockstep, --duration-s (simulated time), --rt, --spin-us,
                                               // --auth-key
    const char *urdf_path = nullptr, *scene_path = nullptr;
    bool check_only = false, engine_xml = false;
};

// --flag VALUE of a declared parameter, within its range; false after saying why
bool parse_param(const vi_plant_param_info &p, vi_plant_params &params)
{
    const std::string flag = std::string("--") + p.flag;
    double *field = reinterpret_cast<double *>(reinterpret_cast<char *>(&params) + p.offset);
    return vi_parse_double("varimp_plant", flag.c_str(), optarg, p.min, p.max, field) == 0;
}

// -1: go on; else the exit code (help printed, or a bad option reported)
int parse_options(int argc, char **argv, Options &o, varimp::PlantConfig &cfg)
{
    static const option fixed[] = {VI_BUS_LONG_OPTIONS,
                                   {"urdf", required_argument, nullptr, 'u'},
                                   {"lcm", required_argument, nullptr, 'm'},
                                   {"scene", required_argument, nullptr, 's'},
                                   {"scene-help", no_argument, nullptr, 'H'},
                                   {"engine", required_argument, nullptr, 'E'},
                                   {"engine-xml", no_argument, nullptr, 'X'},
                                   {"profile", no_argument, nullptr, 'p'},
                                   {"practice-out", required_argument, nullptr, 'F'}};
    constexpr int kFixed = sizeof fixed / sizeof fixed[0], kParam = 1000;  // a declared parameter's code: kParam + i
    static option options[kFixed + VI_PLANT_PARAM_COUNT + 1];
    std::copy(fixed, fixed + kFixed, options);
    for (int i = 0; i < VI_PLANT_PARAM_COUNT; ++i)
        options[kFixed + i] = {VI_PLANT_PARAM_INFO[i].flag, required_argument, nullptr, kParam + i};
    options[kFixed + VI_PLANT_PARAM_COUNT] = {nullptr, 0, nullptr, 0};
    int c;
    while ((c = vi_next_option(argc, argv, options, "varimp_plant", &o.bus)) != -1) {
        switch (c) {
        case 'u': o.urdf_path = optarg; break;
        case 'm': cfg.lcm_url = optarg; break;
        case 'p': cfg.profile = true; break;
        case 'F': cfg.practice_out = optarg; break;
        case 's': o.scene_path = optarg; break;
        case 'E':
            if (!varimp::parse_engine(optarg, cfg.engine)) {
                std::fprintf(stderr, "varimp_plant: --engine %s: not an engine (ode, mujoco)\n", optarg);
                return 2;
            }
            break;
        case 'X': o.engine_xml = true; break;
        case 'k': o.check_only = true; break;
        case 'H': std::fputs(varimp::scene_help().c_str(), stdout); return 0;
        case 'h': usage(stdout); return 0;
        default:
            if (c < kParam || c >= kParam + VI_PLANT_PARAM_COUNT) {
                usage(stderr);
                return 2;
            }
            if (!parse_param(VI_PLANT_PARAM_INFO[c - kParam], cfg.params)) return 2;
        }
    }
    if (!o.check_only && !o.engine_xml && (optind != argc || (!o.bus.uri && !o.urdf_path))) {
        usage(stderr);
        return 2;
    }
    cfg.lockstep = o.bus.lockstep != 0;
    return -1;
}

// The scene (and --check): -1 to go on, else the exit code.
int configure(const Options &o, varimp::PlantConfig &cfg)
{
    std::string error;
    if (o.scene_path && !varimp::load_scene(o.scene_path, cfg.scene, error)) {
        std::fprintf(stderr, "varimp_plant: %s\n", error.c_str());
        return 1;
    }
    if (o.bus.duration_s > 0) cfg.scene.duration_s = o.bus.duration_s;
    const bool external = cfg.scene.human.source == varimp::HumanSource::Can ||
                          cfg.scene.human.source == varimp::HumanSource::Lcm;
    if (cfg.params.pace < 0)
        cfg.params.pace = cfg.lockstep && external ? 1.0 : 0.0;  // a human in the loop keeps real time
    if (!o.check_only) return -1;
    if (!o.scene_path) {
        std::fprintf(stderr, "varimp_plant: --check needs --scene FILE\n");
        return 2;
    }
    std::fputs(varimp::scene_toml(cfg.scene).c_str(), stdout);
    return 0;
}

void summary(const varimp::PlantReport &r, const varimp::PlantConfig &cfg)
{
    const bool profiled = cfg.profile;
    vi_plant_summary s{};
    s.engine = varimp::engine_name(cfg.engine);
    s.steps = r.steps;
    s.commands = r.commands;
    s.last_command_step = r.last_command_step;
    s.brake_step = r.brake_step;
    s.resets = r.resets;
    s.faults = r.faults;
    s.wall_s = r.wall_s;
    s.human_msgs = r.human_msgs;
    s.rx_rejected = static_cast<long long>(vi_frame_rx_refused(&r.rx));
    s.refused_commands = r.refused_commands;
    s.human_rejected = r.human_rejected;
    s.startup_s = r.startup_s;
    s.running_wall_s = r.running_wall_s;
    varimp::put_link_counts(s, r.authenticated ? &r.auth : nullptr, r.faulty ? &r.fault : nullptr);
    s.has_phase_us_per_step = profiled;
    s.has_human_K_N_m = s.has_human_K_v_Ns_m = r.human_model;
    for (int ph = 0; ph < VI_PLANT_PHASE_COUNT; ++ph)
        s.phase_us_per_step[ph] = r.steps > 1 ? 1e6 * r.phase_s[ph] / static_cast<double>(r.steps - 1) : 0.0;
    std::memcpy(s.human_K_N_m, r.human_K_N_m, sizeof s.human_K_N_m);
    std::memcpy(s.human_K_v_Ns_m, r.human_K_v_Ns_m, sizeof s.human_K_v_Ns_m);
    vi_plant_summary_write(stdout, &s);
}

}  // namespace

int main(int argc, char **argv)
{
    Options o;
    static varimp::PlantConfig cfg;
    cfg.lockstep = false;
    int rc = parse_options(argc, argv, o, cfg);
    if (rc >= 0) return rc;
    if ((rc = configure(o, cfg)) >= 0) return rc;
    if (!o.bus.uri && !o.engine_xml) return check_urdf(o.urdf_path, "panda_tcp");
    static varimp::ArmModel arm;
    std::string error;
    const std::string urdf = o.urdf_path ? o.urdf_path : default_urdf();
    if (!varimp::load_arm(urdf.c_str(), "panda_tcp", arm, error)) {
        std::fprintf(stderr, "varimp_plant: %s\n", error.c_str());
        return 1;
    }
    if (o.engine_xml) return print_engine_xml(arm, cfg);
    if (o.bus.rt_prio > 0 && vi_realtime_enter("varimp_plant", o.bus.rt_prio) != 0) return 1;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    static vi_frame_auth auth;  // the key's context: out of the stack frame
    if (o.bus.auth_key && (rc = vi_auth_open_for(&auth, o.bus.auth_key, VI_AUTH_OWN_SESSION, "varimp_plant")) != 0)
        return rc;
    cfg.auth = o.bus.auth_key ? &auth : nullptr;
    vi_can_link link;
    if ((rc = vi_can_open_for(&link, o.bus.uri, "varimp_plant")) != 0) return rc;
    if (o.bus.lockstep && (rc = vi_can_lockstep_check(&link, "varimp_plant")) != 0) {
        vi_can_close(&link);
        return rc;
    }
    link.spin_us = vi_bus_spin_us(&o.bus);
    link.wait_in_read = o.bus.lockstep;  // one system call a wait instead of two (see vi_can_recv)
    varimp::PlantReport r;
    const bool ok = varimp::run_plant(arm, cfg, link, &running, r, error);
    vi_can_close(&link);
    if (!ok) {
        std::fprintf(stderr, "varimp_plant: %s\n", error.c_str());
        return 1;
    }
    summary(r, cfg);
    return 0;
}
