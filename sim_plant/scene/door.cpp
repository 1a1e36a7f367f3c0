#include "door.hpp"

#include <cmath>

namespace varimp {

bool Door::init(dWorldID world, double dt_s, dBodyID hand, const Eigen::Vector3d &handle_m, const DoorParams &p,
                std::string &error)
{
    if (!(p.radius_m > 0.05 && p.radius_m < 2.0) || !(p.mass_kg > 0.0) || !(p.friction_Nm >= 0.0) ||
        !(p.spring_Nm_rad >= 0.0) || !std::isfinite(p.intervention_Nm) || !(p.grasp_stiffness_N_m > 0.0) ||
        !(p.grasp_damping_Ns_m >= 0.0) || !(dt_s > 0.0)) {
        error = "door: radius must be in (0.05, 2) m, mass > 0, friction and spring >= 0, grasp stiffness > 0, damping "
                ">= 0";
        return false;
    }
    p_ = p;
    hinge_ = handle_m + Eigen::Vector3d(p.hinge_offset_m[0], p.radius_m + p.hinge_offset_m[1], 0.0);
    // the grasp point is the handle; with the hinge off its place the panel points from the hinge to it
    const Eigen::Vector3d arm_vec = handle_m - hinge_;
    panel_ = dBodyCreate(world);
    const Eigen::Vector3d com = hinge_ + 0.5 * arm_vec;
    dBodySetPosition(panel_, com.x(), com.y(), com.z());
    dMass m;
    const double L = arm_vec.norm(), I = p.mass_kg * L * L / 12.0;  // rod about its centre
    dMassSetParameters(&m, p.mass_kg, 0, 0, 0, I + 1e-4, I + 1e-4, I + 1e-4, 0, 0, 0);
    dBodySetMass(panel_, &m);
    hinge_joint_ = dJointCreateHinge(world, nullptr);
    dJointAttach(hinge_joint_, panel_, nullptr);
    dJointSetHingeAnchor(hinge_joint_, hinge_.x(), hinge_.y(), hinge_.z());
    dJointSetHingeAxis(hinge_joint_, 0, 0, -1);  // positive angle: the handle turns from -y towards -x
    dJointSetHingeParam(hinge_joint_, dParamVel, 0.0);
    dJointSetHingeParam(hinge_joint_, dParamFMax, p.friction_Nm);
    // the frame: the door cannot close past 0 (a stop 0.01 rad beyond, so that the limit row is not
    // active, and paid for in the LCP, while the closed door rests there); it opens up to 2.5 rad
    dJointSetHingeParam(hinge_joint_, dParamLoStop, -0.01);
    dJointSetHingeParam(hinge_joint_, dParamHiStop, 2.5);
    grasp_ = dJointCreateBall(world, nullptr);
    dJointAttach(grasp_, hand, panel_);
    dJointSetBallAnchor(grasp_, handle_m.x(), handle_m.y(), handle_m.z());
    dJointSetFeedback(grasp_, &feedback_);
    if (p.grasp == GraspKind::Compliant) {
        const double hk = dt_s * p.grasp_stiffness_N_m, c = p.grasp_damping_Ns_m;
        dJointSetBallParam(grasp_, dParamERP, hk / (hk + c));
        dJointSetBallParam(grasp_, dParamCFM, 1.0 / (hk + c));
    }
    return true;
}

void Door::apply(double t_s)
{
    double tau = -p_.spring_Nm_rad * angle_rad();
    if (t_s >= p_.intervention_start_s && t_s < p_.intervention_end_s) tau -= p_.intervention_Nm;
    applied_ = tau;
    dJointAddHingeTorque(hinge_joint_, tau);
}

double Door::angle_rad() const { return dJointGetHingeAngle(hinge_joint_); }
double Door::rate_rad_s() const { return dJointGetHingeAngleRate(hinge_joint_); }

}  // namespace varimp
