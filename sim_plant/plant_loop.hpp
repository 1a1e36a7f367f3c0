// The plant process's step loop on the CAN bus: JointState k out (and PlantStatus every 10 steps), the
// TorqueCommand for k in, one ODE step. Two clocks on the same code path:
//  - lock-step: waits for the command that answers state k (StateStep == k), then steps; no wall clock;
//  - real time: a 1 kHz absolute-deadline clock; the latest valid command is applied at each tick.
// Until the first valid command the arm is held (braked, no fault); in lock-step the first state is
// repeated every 100 ms until a controller answers. Watchdog: then no valid command for watchdog_ms of
// simulated time brakes the arm (hinge motors hold it,
// gravity still compensated), reports it in PlantStatus (State 2, fault bit) and recovers only on an
// explicit reset: an EmergencyStop frame with Active = 0. EmergencyStop with Active = 1 brakes at once.
// With lcm_url set, the plant's ground truth goes out on LCM every step (encoded into a fixed buffer).
// The scene's wrenches (human, virtual field, contact) act at the TCP; the human's goes out as the F/T
// sensor's FtWrench frame every step unless it comes from CAN FtWrench frames itself (human.source = "can").
#pragma once

#include <csignal>
#include <string>

#include "arm_model.hpp"
#include "door.hpp"
#include "scene.hpp"

extern "C" {
#include "io/can_link.h"
#include "protocol/frame_codec.h"
}

namespace varimp {

enum PlantFault : unsigned {
    kPlantFaultWatchdog = 1u << 0,  // no valid torque command within the watchdog time
    kPlantFaultEstop = 1u << 1,     // an EmergencyStop frame asked for a stop
    kPlantFaultTorqueLimit = 1u << 2,  // a torque command beyond the joint's limit: refused (not applied)
    kPlantFaultTorqueRate = 1u << 3,   // a torque command changing faster than rate_max_Nm_s: refused
};

struct PlantConfig {
    bool lockstep = true;
    double dt_s = 1e-3;
    Scene scene{};                     // duration, start posture, gravity compensation, friction, the world
    double watchdog_ms = 3.0;          // simulated time without a valid command before braking
    double rate_max_Nm_s = 1000.0;     // the Panda's torque-rate limit: a faster-changing command is refused
    double lockstep_wait_ms = 500.0;   // wall time to wait for the command of one step in lock-step
    double startup_wait_s = 30.0;      // lock-step: wall time for a controller to answer the first state
    const char *lcm_url = nullptr;     // ground truth on VARIMP_GROUND_TRUTH every step (and, with human.source =
                                       // "lcm", human_force_t in on VARIMP_HUMAN_FORCE); NULL: off
};

struct PlantReport {
    long steps = 0;
    long commands = 0;                 // valid commands applied
    long human_rejected = 0;           // human wrenches (CAN or LCM) refused: bounds, rate, validity
    long refused_commands = 0;         // commands beyond the torque limits (refused, latch kPlantFaultTorqueLimit)
    long last_command_step = -1;
    long brake_step = -1;              // first braked step, -1 if never
    long resets = 0;
    unsigned faults = 0;               // latched PlantFault bits (cleared by a reset)
    double wall_s = 0.0;
    vi_frame_rx_stats rx{};
    vi_can_link_stats link{};
    long human_msgs = 0;               // FtWrench frames (source can) or LCM messages (source lcm) applied
};

// Runs until duration_s of simulated time, or until *running is 0. false + message on a link error.
bool run_plant(const ArmModel &arm, const PlantConfig &cfg, vi_can_link &link, volatile sig_atomic_t *running,
               PlantReport &report, std::string &error);

}  // namespace varimp
