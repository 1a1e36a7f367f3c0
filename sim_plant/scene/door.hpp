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

struct DoorParams {
    double radius_m = 0.30;             // hinge axis to handle
    double mass_kg = 3.0;               // panel (uniform rod from the hinge to the handle, for its inertia)
    double friction_Nm = 0.05;          // hinge Coulomb friction
    double spring_Nm_rad = 0.0;         // closing spring
    double hinge_offset_m[2] = {0, 0};  // hinge x, y off its nominal place
    double intervention_Nm = 0.0;       // resisting torque during [intervention_start_s, intervention_end_s)
    double intervention_start_s = 0.0, intervention_end_s = 0.0;
    // The grasp. No published translational stiffness of a SoftHand power grasp was found (Catalano et al.,
    // IJRR 33(5), 2014: "very soft" elastic ligaments, joint not grasp stiffness): 1000 N/m, the order of
    // paper 1's stiffness along the panel (700-900 N/m), so that hand and arm share the planner's mismatch;
    // 30 Ns/m, a damping ratio of 0.5 on the panel's 1 kg at the handle (a third of the 3 kg rod).
    GraspKind grasp = GraspKind::Compliant;
    double grasp_stiffness_N_m = 1000.0;
    double grasp_damping_Ns_m = 30.0;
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
