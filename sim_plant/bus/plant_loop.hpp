// The plant process's step loop on the CAN bus: JointState k out (and PlantStatus every 10 steps), the
// TorqueCommand for k in, one step of the physics engine (ODE or MuJoCo). Two clocks on the same code path:
//  - lock-step: waits for the command that answers state k (StateStep == k), then steps; no wall clock.
//    Braked, it waits for each answer only up to one step's dt_s of wall time, then steps on (no longer
//    than a 1 kHz clock, never running ahead unanswered), so a controller can always answer it and
//    control resumes after a release;
//  - real time: a 1 kHz absolute-deadline clock; the latest valid command is applied at each tick.
// Until the first valid command the arm is held (braked, no fault); in lock-step the first state is
// repeated every 10 ms until a controller answers. What brakes the arm and what a release clears is the
// plant guard's (bus/plant_guard.h): the torque-limit and rate reflex, the watchdog (watchdog_ms of
// simulated time without a valid command), EmergencyStop Active = 1 (brake) and Active = 0 (the explicit
// reset: clears every latched fault). Braked, a dry friction at each joint holds the arm, gravity still compensated.
// With lcm_url set, the plant's ground truth goes out on LCM every step (encoded into a fixed buffer).
// The scene's wrenches (human, virtual field, contact) act at the TCP; the human's goes out as the F/T
// sensor's FtWrench frame every step unless it comes from CAN FtWrench frames itself (human.source = "can").
#pragma once

#include <csignal>
#include <string>

#include "arm_model.hpp"
#include "door.hpp"
#include "engine.hpp"
#include "scene.hpp"

extern "C" {
#include "io/can_link.h"
#include "io/can_fault.h"
#include "protocol/frame_auth.h"
#include "protocol/frame_codec.h"
#include "plant_guard.h"
#include "sim/plant_params.h"
}

namespace varimp {

struct PlantConfig {
    bool lockstep = true;
    double dt_s = VI_CONTROL_PERIOD_S;
    EngineKind engine = EngineKind::Ode;  // --engine: the physics under the scene
    Scene scene{};                        // duration, start posture, gravity compensation, friction, the world
    double rate_max_Nm_s = VI_PANDA_TAU_RATE_MAX_NM_S;  // a faster-changing command is refused
    // watchdog_ms, lockstep_wait_ms, startup_wait_s, pace (< 0: the program's default): declared/plant.toml
    vi_plant_params params = VI_PLANT_PARAMS_DEFAULTS;
    bool profile = false;                // time each phase of a step (PlantReport::phase_s)
    const char *lcm_url = nullptr;       // ground truth on VARIMP_GROUND_TRUTH every step (and, with human.source =
                                         // "lcm", human_force_t in on VARIMP_HUMAN_FORCE); NULL: off
    const char *practice_out = nullptr;  // human.source = "model": the feedforward this trial taught the operator
                                         // (scene/human_practice.hpp), written here at the end; NULL: none
    vi_frame_auth *auth = nullptr;       // --auth-key: every frame sent with its tag, every frame taken by its tag
};

struct PlantReport {
    long steps = 0;
    long commands = 0;          // valid commands applied
    long human_rejected = 0;    // human wrenches (CAN or LCM) refused: bounds, rate, validity
    long refused_commands = 0;  // commands beyond the torque limits (refused: TORQUE_LIMIT or TORQUE_RATE latched)
    long last_command_step = -1;
    long brake_step = -1;  // first braked step, -1 if never
    long resets = 0;
    unsigned faults = 0;  // latched vi_plant_fault bits (cleared by a reset)
    double wall_s = 0.0;
    double startup_s = 0.0;       // wall time to the first answered state (the controller's start)
    double running_wall_s = 0.0;  // wall time after it: steps - 1 round trips
    vi_frame_rx_stats rx{};
    bool authenticated = false;  // --auth-key: auth holds its counts
    vi_frame_auth_stats auth{};
    bool faulty = false;  // a faulty: link: fault holds what its model did
    vi_can_fault_stats fault{};
    vi_can_link_stats link{};
    long human_msgs = 0;  // FtWrench frames (source can) or LCM messages (source lcm) applied
    // wall time per phase of a step, summed over the steps after the first answered one [s]: where a
    // lock-step round trip goes
    enum Phase { kSense, kSend, kWait, kGroundTruth, kPhysics, kPhases };
    double phase_s[kPhases] = {0};
    bool human_model = false;  // the operator model pushed: its arm's impedance per axis of task coordinates
    double human_K_N_m[3] = {0}, human_K_v_Ns_m[3] = {0};
};
inline const char *const kPlantPhaseNames[PlantReport::kPhases] = {"sense", "send", "wait", "ground_truth", "physics"};

// Runs until duration_s of simulated time, or until *running is 0. false + message on a link error.
bool run_plant(const ArmModel &arm, const PlantConfig &cfg, vi_can_link &link, volatile sig_atomic_t *running,
               PlantReport &report, std::string &error);

}  // namespace varimp
