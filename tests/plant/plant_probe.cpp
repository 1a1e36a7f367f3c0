// Test probe of the plant's dynamics: one command per stdin line, one result line each. The dynamics commands
// step the engine of the last `engine NAME` line (ode, the default, or mujoco).
//   engine NAME                        -> "ok" (or the error on stderr and exit 1)
//   gravity q1..q7                     -> g(q) [Nm]
//   accel DT q1..q7 tau1..tau7         -> joint accelerations after one step from rest [rad/s^2]
//                                         (gravity on, no compensation)
//   swing DT SECONDS q1..q7            -> peak kinetic energy, max |E(t) - E(0)|, E(0) - E(end) [J]
//                                         (passive, no friction, no compensation)
//   hold SECONDS q1..q7                -> max |q(t) - q0| [rad] with gravity compensation, zero command
//   cross6 SECONDS TAU6 q1..q7         -> max |q6 step| [rad], final q6 (joint 6 pushed by TAU6 [Nm])
//   bench STEPS DOOR q1..q7            -> plant steps per second (1 ms steps of the plant's body: TCP state,
//                                         scene wrenches, gravity compensation, engine step; a joint PD holds
//                                         the arm about q while joint 1 swings; DOOR 1: the door scene, grasped
//                                         at the start TCP, else the free scene), then 1 if the engine diverged
//   plant STEPS HELD tau1..tau7        -> the plant's body (bus/plant_body.hpp) on the last scene, from its start:
//                                         STEPS steps of motor torque tau [Nm] (HELD 1: braked); then q (7),
//                                         dq (7), door angle and rate, the grasp's force on the hand (3), and the
//                                         scene's contact wrench at the first step (6)
//   torques STEPS G q1..q7 a1..a7 f1..f7
//                                      -> q at 1 s and at the end, then steps per second: 1 ms steps from
//                                         rest under tau_i(t) = a_i cos(2 pi f_i t) [Nm], gravity G [m/s^2]
//                                         (the torque sequence of the MuJoCo and pinocchio anchors,
//                                         tests/bench/bench_anchors.py)
// The scene laws, on the scene of the last `scene FILE` line (task coordinates, see sim_plant/scene/scene.hpp):
//   scene FILE                         -> "ok", or the loader's error on stderr and exit 1
//   field x y z vx vy vz               -> d [N]
//   contact x y z vx vy vz t           -> F [N], penetration depth [m]
//   surface x y                        -> z_s [m], normal (3)
//   human t x y z vx vy vz             -> target p (3), v (3), a (3), pass, f_h [N] (3), progress g
//   impedance                          -> the operator arm's K [N/m] (3) and K_v [Ns/m] (3), co-contraction included
//   practise t x y z vx vy vz          -> the arm's feedback force (3), fed to this scene's practice trial
//   learned                            -> the practice trial's learned profile: progress F_x F_y per node, one line
//   friction dq1..dq7                  -> joint friction torques [Nm]
//   passes                             -> the human's pass durations [s]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "arm_model.hpp"
#include "door.hpp"
#include "human_operator.hpp"
#include "plant_body.hpp"
#include "joint_friction.hpp"
#include "scene.hpp"
#include "scene_world.hpp"
#include "surface_contact.hpp"
#include "virtual_field.hpp"
#include "engine.hpp"

using namespace varimp;

namespace {

EngineKind g_engine = EngineKind::Ode;

// the probe's engine with the arm at rest at q0 (nothing else in its world); exits on failure
std::unique_ptr<PhysicsEngine> arm_engine(const ArmModel &arm, const double *q0, double dt, double g)
{
    std::string err;
    std::unique_ptr<PhysicsEngine> e = make_engine(g_engine, err);
    if (!e || !e->init(arm, q0, dt, g, WorldSpec{}, err)) {
        std::fprintf(stderr, "plant_probe: %s\n", err.c_str());
        std::exit(1);
    }
    return e;
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc != 2) {
        std::fprintf(stderr, "usage: plant_probe URDF < commands\n");
        return 2;
    }
    ArmModel arm;
    std::string err;
    if (!load_arm(argv[1], "panda_tcp", arm, err)) {
        std::fprintf(stderr, "plant_probe: %s\n", err.c_str());
        return 1;
    }
    const double g = 9.81;
    char buf[4096];
    Scene scene;
    HumanOperator human;
    std::unique_ptr<PracticeTrial> practice;
    auto print = [](const double *x, int k, bool first) {
        for (int i = 0; i < k; ++i) std::printf(first && i == 0 ? "%.17g" : " %.17g", x[i]);
    };
    while (std::fgets(buf, sizeof buf, stdin)) {
        std::istringstream in(buf);
        std::string cmd;
        in >> cmd;
        if (cmd == "engine") {
            std::string name;
            in >> name;
            if (!parse_engine(name, g_engine)) {
                std::fprintf(stderr, "plant_probe: no engine '%s'\n", name.c_str());
                return 1;
            }
            std::string err2;
            if (!make_engine(g_engine, err2)) {
                std::fprintf(stderr, "plant_probe: %s\n", err2.c_str());
                return 1;
            }
            std::printf("ok\n");
            std::fflush(stdout);
            continue;
        }
        if (cmd == "scene") {
            std::string path;
            in >> path;
            scene = Scene{};
            if (!load_scene(path, scene, err)) {
                std::fprintf(stderr, "%s\n", err.c_str());
                return 1;
            }
            const bool contact = scene.kind == SceneKind::Carving || scene.kind == SceneKind::Grinding;
            human.init(scene.human, contact ? &scene.contact : nullptr, scene.kind == SceneKind::Grinding,
                       scene.kind == SceneKind::Field ? &scene.field : nullptr);
            practice = std::make_unique<PracticeTrial>(
                scene.human.feedforward.empty() ? zero_profile(scene.human.iterations, scene.human.practice_nodes)
                                                : scene.human.feedforward);
            std::printf("ok\n");
            std::fflush(stdout);
            continue;
        }
        std::vector<double> v;
        double x;
        while (in >> x) v.push_back(x);
        const int n = arm.dof;
        if (cmd == "gravity" && (int)v.size() == n) {
            double tau[kMaxJoints];
            arm_gravity(arm, v.data(), g, tau);
            for (int i = 0; i < n; ++i) std::printf(i ? " %.17g" : "%.17g", tau[i]);
        } else if (cmd == "accel" && (int)v.size() == 1 + 2 * n) {
            const std::unique_ptr<PhysicsEngine> sim = arm_engine(arm, v.data() + 1, v[0], g);
            sim->step(v.data() + 1 + n);
            double dq[kMaxJoints];
            sim->state(nullptr, dq);
            for (int i = 0; i < n; ++i) std::printf(i ? " %.17g" : "%.17g", dq[i] / v[0]);
        } else if (cmd == "swing" && (int)v.size() == 2 + n) {
            const std::unique_ptr<PhysicsEngine> sim = arm_engine(arm, v.data() + 2, v[0], g);
            const double E0 = sim->kinetic_energy_J() + sim->potential_energy_J();
            double peak = 0.0, drift = 0.0;
            const double zero[kMaxJoints] = {0};
            for (long k = 0, steps = std::lround(v[1] / v[0]); k < steps; ++k) {
                sim->step(zero);
                const double ke = sim->kinetic_energy_J();
                peak = std::fmax(peak, ke);
                drift = std::fmax(drift, std::fabs(ke + sim->potential_energy_J() - E0));
            }
            const double loss = E0 - (sim->kinetic_energy_J() + sim->potential_energy_J());
            std::printf("%.17g %.17g %.17g", peak, drift, loss);
        } else if (cmd == "hold" && (int)v.size() == 1 + n) {
            const std::unique_ptr<PhysicsEngine> sim = arm_engine(arm, v.data() + 1, 1e-3, g);
            double q[kMaxJoints], tau[kMaxJoints], worst = 0.0;
            for (long k = 0, steps = std::lround(v[0] / 1e-3); k < steps; ++k) {
                sim->state(q, nullptr);
                arm_gravity(arm, q, g, tau);
                sim->step(tau);
                sim->state(q, nullptr);
                for (int i = 0; i < n; ++i) worst = std::fmax(worst, std::fabs(q[i] - v[1 + i]));
            }
            std::printf("%.17g", worst);
        } else if (cmd == "cross6" && (int)v.size() == 2 + n) {
            const std::unique_ptr<PhysicsEngine> sim = arm_engine(arm, v.data() + 2, 1e-3, g);
            double q[kMaxJoints], prev[kMaxJoints], tau[kMaxJoints], worst = 0.0;
            sim->state(prev, nullptr);
            for (long k = 0, steps = std::lround(v[0] / 1e-3); k < steps; ++k) {
                arm_gravity(arm, prev, g, tau);
                tau[5] += v[1];
                sim->step(tau);
                sim->state(q, nullptr);
                worst = std::fmax(worst, std::fabs(q[5] - prev[5]));
                std::memcpy(prev, q, sizeof q);
            }
            std::printf("%.17g %.17g", worst, q[5]);
        } else if (cmd == "bench" && (int)v.size() == 2 + n) {
            // the plant loop's step without the bus: state, kinematics, the scene's wrenches, gravity
            // compensation, the engine's step
            Scene bench_scene;
            bench_scene.kind = v[1] > 0.5 ? SceneKind::Door : SceneKind::Free;
            std::memcpy(bench_scene.q0_rad, v.data() + 2, sizeof(double) * (size_t)n);
            PlantBody body(arm, bench_scene, 1e-3, g_engine);
            if (!body.init(false, err)) {
                std::fprintf(stderr, "%s\n", err.c_str());
                return 1;
            }
            static Sensed sensed;
            double tau[kMaxJoints] = {0};
            timespec t0, t1;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            const long steps = std::lround(v[0]);
            for (long k = 0; k < steps; ++k) {
                body.sense(k, 0.0, sensed);
                // a joint PD about the start holds the arm (an unheld arm flails through singular postures for
                // minutes) while joint 1 is swung by a slow torque
                for (int i = 0; i < n; ++i) tau[i] = 50.0 * (v[2 + i] - sensed.q[i]) - 5.0 * sensed.dq[i];
                tau[0] += 5.0 * std::sin(1e-3 * (double)k);
                body.command(sensed, tau, false);
                body.step(k, sensed);
            }
            clock_gettime(CLOCK_MONOTONIC, &t1);
            const double s = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
            body.sim->state(sensed.q, nullptr);
            std::printf("%.1f %d", (double)steps / s, std::isfinite(sensed.q[0]) ? 0 : 1);
        } else if (cmd == "plant" && (int)v.size() == 2 + n) {
            PlantBody body(arm, scene, 1e-3, g_engine);
            if (!body.init(false, err)) {
                std::fprintf(stderr, "%s\n", err.c_str());
                return 1;
            }
            static Sensed sensed;
            Eigen::Matrix<double, 6, 1> contact0 = Eigen::Matrix<double, 6, 1>::Zero();
            for (long k = 0, steps = std::lround(v[0]); k < steps; ++k) {
                body.sense(k, 0.0, sensed);
                if (k == 0) contact0 = sensed.wr.contact;
                body.command(sensed, v.data() + 2, v[1] > 0.5);
                body.step(k, sensed);
            }
            double q[kMaxJoints], dq[kMaxJoints];
            body.sim->state(q, dq);
            const double door[2] = {body.sim->hinge_angle_rad(), body.sim->hinge_rate_rad_s()};
            const Eigen::Vector3d f = body.sim->grasp_force_on_hand_N();
            print(q, n, true);
            print(dq, n, false);
            print(door, 2, false);
            print(f.data(), 3, false);
            print(contact0.data(), 6, false);
        } else if (cmd == "torques" && (int)v.size() == 2 + 3 * n) {
            const std::unique_ptr<PhysicsEngine> sim = arm_engine(arm, v.data() + 2, 1e-3, v[1]);
            const double *amp = v.data() + 2 + n, *f = amp + n;
            double q1[kMaxJoints] = {0}, q[kMaxJoints], tau[kMaxJoints];
            timespec t0, t1;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            const long steps = std::lround(v[0]);
            for (long k = 0; k < steps; ++k) {
                const double t = 1e-3 * (double)k;
                for (int i = 0; i < n; ++i) tau[i] = amp[i] * std::cos(2.0 * M_PI * f[i] * t);
                sim->step(tau);
                if (k + 1 == 1000) sim->state(q1, nullptr);
            }
            clock_gettime(CLOCK_MONOTONIC, &t1);
            sim->state(q, nullptr);
            print(q1, n, true);
            print(q, n, false);
            std::printf(" %.1f",
                        (double)steps / ((double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec)));
        } else if (cmd == "field" && v.size() == 6) {
            const Eigen::Vector3d d = field_force(scene.field, Eigen::Vector3d(v.data()),
                                                  Eigen::Vector3d(v.data() + 3));
            print(d.data(), 3, true);
        } else if (cmd == "contact" && v.size() == 7) {
            double depth;
            const bool curved = scene.kind == SceneKind::Grinding;
            const Eigen::Vector3d f = contact_force(scene.contact, curved, Eigen::Vector3d(v.data()),
                                                    Eigen::Vector3d(v.data() + 3), v[6], &depth);
            print(f.data(), 3, true);
            print(&depth, 1, false);
        } else if (cmd == "surface" && v.size() == 2) {
            const SurfacePoint sp = surface_at(scene.contact, scene.kind == SceneKind::Grinding, v[0], v[1]);
            print(&sp.height_m, 1, true);
            print(sp.normal.data(), 3, false);
        } else if (cmd == "human" && v.size() == 7) {
            const HumanTarget h = human.target(v[0]);
            const Eigen::Vector3d f = human.force_N(h, Eigen::Vector3d(v.data() + 1), Eigen::Vector3d(v.data() + 4));
            const double pass = h.pass;
            print(h.p_m.data(), 3, true);
            print(h.v_m_s.data(), 3, false);
            print(h.a_m_s2.data(), 3, false);
            print(&pass, 1, false);
            print(f.data(), 3, false);
            print(&h.progress, 1, false);
        } else if (cmd == "impedance" && v.empty()) {
            print(human.stiffness_N_m().data(), 3, true);
            print(human.viscosity_Ns_m().data(), 3, false);
        } else if (cmd == "practise" && v.size() == 7 && practice) {
            const HumanTarget h = human.target(v[0]);
            const Eigen::Vector3d f = human.feedback_N(h, Eigen::Vector3d(v.data() + 1), Eigen::Vector3d(v.data() + 4));
            practice->observe(h.progress, f.head<2>());
            print(f.data(), 3, true);
        } else if (cmd == "learned" && v.empty() && practice) {
            const FeedforwardProfile l = practice->learned(scene.human.practice_retention, scene.human.practice_rate,
                                                           scene.human.practice_spread);
            for (size_t j = 0; j < l.progress.size(); ++j) {
                print(&l.progress[j], 1, j == 0);
                print(l.F_N[j].data(), 2, false);
            }
        } else if (cmd == "passes" && v.empty()) {
            print(human.pass_durations_s().data(), (int)human.pass_durations_s().size(), true);
        } else if (cmd == "friction" && (int)v.size() == n) {
            double tau[kMaxJoints];
            joint_friction(scene.friction, n, v.data(), tau);
            print(tau, n, true);
        } else {
            std::fprintf(stderr, "plant_probe: bad command line: %s", buf);
            return 1;
        }
        std::printf("\n");
        std::fflush(stdout);
    }
    return 0;
}
