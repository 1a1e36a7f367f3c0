// The door scene of paper 1: a door panel on a vertical hinge, its handle grasped by the TCP (a ball
// joint between the last link and the panel at the handle), low hinge friction (a hinge motor with a
// torque limit), an optional closing spring, and an external intervention: a resisting torque on the
// door over a time window. The door is placed so that its handle is at the TCP at the start: closed, the
// panel runs from the hinge along -y to the handle; the hinge can sit off that nominal place (the
// paper's position uncertainty). Angle 0 = closed (the frame stops it 0.01 rad beyond), positive = opening
// towards -x, up to 2.5 rad.
#pragma once

#include <string>

#include <Eigen/Dense>
#include <ode/ode.h>

namespace varimp {

struct DoorParams {
    double radius_m = 0.30;           // hinge axis to handle
    double mass_kg = 3.0;             // panel (uniform rod from the hinge to the handle, for its inertia)
    double friction_Nm = 0.05;        // hinge Coulomb friction
    double spring_Nm_rad = 0.0;       // closing spring
    double hinge_offset_m[2] = {0, 0};  // hinge x, y off its nominal place
    double intervention_Nm = 0.0;     // resisting torque during [intervention_start_s, intervention_end_s)
    double intervention_start_s = 0.0, intervention_end_s = 0.0;
};

class Door {
public:
    // Builds the door in world with its handle at handle_m (grasped by hand), or false + message.
    bool init(dWorldID world, dBodyID hand, const Eigen::Vector3d &handle_m, const DoorParams &p, std::string &error);
    // Spring, friction and intervention torques for this step (time t [s]).
    void apply(double t_s);
    double angle_rad() const;
    double rate_rad_s() const;
    Eigen::Vector3d hinge_m() const { return hinge_; }
    double applied_Nm() const { return applied_; }
    // Force the handle exerts on the hand [N, O frame] during the last step (ODE joint feedback).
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
