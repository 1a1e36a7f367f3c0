// What the plant process says and hears besides the lock-step protocol (plant_node.h): the ground truth it
// publishes, the F/T sensor's frame, and a human's wrench from LCM, each checked before it is used.
#pragma once

#include <Eigen/Geometry>

#include <lcm/lcm.h>

#include "arm_model.hpp"
#include "scene.hpp"
#include "scene_world.hpp"
#include "varimp_ground_truth_t.h"
#include "varimp_human_force_t.h"

extern "C" {
#include "io/auth_link.h"
#include "io/can_link.h"
#include "plant_guard.h"
#include "plant_node.h"
#include "protocol/varimp_frames.h"
}

namespace varimp {

using Wrench6 = Eigen::Matrix<double, 6, 1>;  // force [N], torque [Nm]

// What one step measured: the arm's state and kinematics, and the scene's wrenches on it.
struct Sensed {
    double q[kMaxJoints], dq[kMaxJoints];
    Eigen::Isometry3d T_joint[kMaxJoints], T_tcp;
    varimp_ground_truth_t gt{};
    SceneWrenches wr;
    vi_joint_state_msg js{};
};

// TCP pose and twist from the joint frames of one kinematics pass: what the ground truth reports.
void tcp_state(const ArmModel &arm, const Eigen::Isometry3d *T, const Eigen::Isometry3d &tcp, const double *dq,
               varimp_ground_truth_t &gt);

// The rest of the ground truth of step k at t_s (utime): the guard's state, joints, torques, the scene's
// wrenches and the door.
void ground_truth_of(const ArmModel &arm, const Sensed &s, const SceneWorld &world, long k, double dt_s, double t_s,
                     const vi_plant_guard_state &guard, const double *tau_motor_Nm, const double *tau_friction_Nm,
                     varimp_ground_truth_t &gt);

// The F/T sensor's frame for the human's wrench this step (source: who pushed).
vi_ft_wrench_msg ft_wrench_of(const SceneWrenches &wr, HumanSource source);

// The joint state as the controller sees it, delay_steps old (--state-delay-ms): q, dq and tau_J of step k - D
// in the frame of step k (the first state until step D), so the lock-step answer rule holds and the loop has a
// delay of exactly D steps. Fixed storage: no allocation in the loop.
struct StateDelay {
    static constexpr int kMaxSteps = 100;
    int steps = 0;
    vi_joint_state_msg past[kMaxSteps + 1]{};
    // js of step k out as the state of step k - steps
    void apply(long k, vi_joint_state_msg &js);
};

// Each message's frame counter (frame_codec seals it into the frame).
struct FrameCounters {
    uint8_t joint_state = 0, ft_wrench = 0, plant_status = 0;
};
// The plant's side of the CAN link: what it sends, and a link failure as the error's text.
struct PlantBus {
    vi_can_link &link;
    FrameCounters counters;
    std::string &error;
    vi_frame_auth *auth;  // --auth-key: each frame goes out with its tag (NULL: without)
    // Step k's frames in one system call: JointState, FtWrench (unless the human's wrench comes from CAN itself)
    // and PlantStatus when the node says it is due
    bool send_step(const Sensed &s, long k, HumanSource human, const vi_plant_node &node);
    // the first state again: a controller that opened its link after it was sent starts on this one
    bool send_state(const vi_joint_state_msg &js);
    // false, with rc (vi_can_recv's) as the error
    bool failed_receive(int rc);

private:
    bool send(const vi_can_frame *frames, int n, const char *names);
    bool fail(const char *what, int rc);
};

// Why no controller answered, when authentication can say (with --auth-key; "" without).
std::string no_answer_hint(const vi_frame_auth *auth);

// A human wrench the plant applies: finite, |F| and |T| within the scene's bounds.
bool wrench_within(const double F[3], const double T[3], double max_force_N, double max_torque_Nm);
// An FtWrench frame from CAN as the human's wrench (human.source = "can"); false if out of the scene's bounds.
bool wrench_from_can(const vi_ft_wrench_msg &ft, const HumanParams &human, Wrench6 &w);

struct PlantConfig;
struct PlantReport;
// The node's parameters from the arm's limits and the plant's safety parameters.
vi_plant_node_params plant_node_params(const ArmModel &arm, const PlantConfig &cfg, double repeat_s);
// The node's counts (commands, refusals, frames refused) and the guard's latched faults, into the report.
void node_report(const vi_plant_node &node, PlantReport &r);

// LCM: the ground truth out, human_force_t in (human.source = "lcm"), rate- and range-checked.
struct PlantLcm {
    lcm_t *lcm = nullptr;
    varimp_human_force_t_subscription_t *human = nullptr;  // owned: LCM frees it on unsubscribe only
    varimp_human_force_t msg{};                            // the latest accepted message
    bool fresh = false;
    long accepted = 0, rejected = 0;
    double max_force_N = 0.0, max_torque_Nm = 0.0, max_rate_hz = 0.0;
    double window_start_s = -1.0;  // the rate bound: messages counted per 1 s window
    long in_window = 0;
    uint8_t gt_buf[4096] = {0};  // ground truth encoded here: no allocation in the loop

    ~PlantLcm();
    // url NULL: off (then human.source = "lcm" is an error); false with the reason
    bool open(const char *url, const HumanParams &human, bool subscribe, std::string &error);
    bool publish(const varimp_ground_truth_t &gt);
    // the message read since the last call, once: its wrench and how long it holds [s]
    bool take_human(Wrench6 &w, double &valid_s);
    // the human messages that came meanwhile, at most 16; false if reading failed
    bool drain();
};

}  // namespace varimp
