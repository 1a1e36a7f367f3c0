// The door scene of paper 1: a door panel on a vertical hinge, its handle grasped by the TCP, low hinge
// friction (a hinge motor with a torque limit), an optional closing spring, and an external intervention: a
// resisting torque on the door over a time window. The grasp is a ball joint between the last link and the
// panel at the handle: rigid, or (default) compliant, an isotropic spring-damper F = -k d - c d' between
// hand and handle, as the Pisa/IIT SoftHand paper 1's Panda carried (ODE's soft constraint: ERP = h k /
// (h k + c), CFM = 1 / (h k + c) at step h make the joint that spring, integrated implicitly). The door is placed so
// that its handle is at the TCP at the start: closed, the panel runs from the hinge along -y to the handle; the hinge
// can sit off that nominal place (the paper's position uncertainty). Angle 0 = closed (the frame stops it 0.01 rad
// beyond), positive = opening towards -x, up to 2.5 rad.
#pragma once

#include <string>

#include <Eigen/Dense>
#include <ode/ode.h>

namespace varimp {

enum class GraspKind { Rigid, Compliant };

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
    // Builds the door in world (stepped at dt_s) with its handle at handle_m (grasped by hand), or false + message.
    bool init(dWorldID world, double dt_s, dBodyID hand, const Eigen::Vector3d &handle_m, const DoorParams &p,
              std::string &error);
    // Spring, friction and intervention torques for this step (time t [s]).
    void apply(double t_s);
    double angle_rad() const;
    double rate_rad_s() const;
    Eigen::Vector3d hinge_m() const { return hinge_; }
    double applied_Nm() const { return applied_; }
    // Force the handle exerts on the hand [N, O frame] during the last step (ODE joint feedback: the grasp
    // spring's force when compliant).
    Eigen::Vector3d hand_force_N() const { return Eigen::Vector3d(feedback_.f1[0], feedback_.f1[1], feedback_.f1[2]); }

private:
    DoorParams p_{};
    dBodyID panel_ = nullptr;
    dJointID hinge_joint_ = nullptr, grasp_ = nullptr;
    Eigen::Vector3d hinge_ = Eigen::Vector3d::Zero();
    double applied_ = 0.0;
    dJointFeedback feedback_{};
};

}  // namespace varimp
