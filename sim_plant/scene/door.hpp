// The door scene of paper 1: a door panel on a vertical hinge, its handle grasped by the TCP, low hinge
// friction (Coulomb, the engine's torque-limited hold), an optional closing spring, and an external intervention: a
// resisting torque on the door over a time window. The grasp holds the last link and the panel at the handle:
// rigid (a ball joint), or (default) compliant, an isotropic spring-damper F = -k d - c d' between hand and
// handle, as the Pisa/IIT SoftHand paper 1's Panda carried; or none (the hand does not hold it: the hinge's
// own tests). The engine builds panel, hinge and grasp (engine.hpp); the spring and the intervention are
// torques the door puts on the hinge each step, the same on every engine. The door is placed so
// that its handle is at the TCP at the start: closed, the panel runs from the hinge along -y to the handle; the hinge
// can sit off that nominal place (the paper's position uncertainty). Angle 0 = closed (the frame stops it 0.01 rad
// beyond), positive = opening towards -x, up to 2.5 rad.
#pragma once

#include <string>

#include <Eigen/Dense>

#include "engine.hpp"

namespace varimp {

enum class GraspKind { Rigid, Compliant, None };

// The door's parameters: defaults, ranges and units declared with the scene's keys ([door],
// tools/varimp_tools/declared/scene.toml, where the grasp's numbers are argued).
struct DoorParams {
    double radius_m;           // hinge axis to handle
    double mass_kg;            // panel (uniform rod from the hinge to the handle, for its inertia)
    double friction_Nm;        // hinge Coulomb friction
    double spring_Nm_rad;      // closing spring
    double hinge_offset_m[2];  // hinge x, y off its nominal place
    double intervention_Nm;    // resisting torque during [intervention_start_s, intervention_end_s)
    double intervention_start_s, intervention_end_s;
    GraspKind grasp;  // the hand on the handle: a compliant spring-damper or a rigid ball joint
    double grasp_stiffness_N_m;
    double grasp_damping_Ns_m;
};

class Door {
public:
    // Checks p and describes the door with its handle at handle_m (grasped by the hand) into world, which the
    // engine then builds; false + message.
    bool plan(const Eigen::Vector3d &handle_m, const DoorParams &p, WorldSpec &world, std::string &error);
    // The engine that built it.
    void attach(PhysicsEngine &engine) { engine_ = &engine; }
    // Spring, friction and intervention torques for this step (time t [s]).
    void apply(double t_s);
    double angle_rad() const;
    double rate_rad_s() const;
    Eigen::Vector3d hinge_m() const { return hinge_; }
    double applied_Nm() const { return applied_; }
    // Force the handle exerts on the hand [N, O frame] during the last step (the grasp spring's when compliant).
    Eigen::Vector3d hand_force_N() const { return engine_->grasp_force_on_hand_N(); }

private:
    DoorParams p_{};
    PhysicsEngine *engine_ = nullptr;
    Eigen::Vector3d hinge_ = Eigen::Vector3d::Zero();
    double applied_ = 0.0;
};

}  // namespace varimp
