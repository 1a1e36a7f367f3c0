#include "door.hpp"

#include <cmath>

namespace varimp {

bool Door::plan(const Eigen::Vector3d &handle_m, const DoorParams &p, WorldSpec &world, std::string &error)
{
    if (!(p.radius_m > 0.05 && p.radius_m < 2.0) || !(p.mass_kg > 0.0) || !(p.friction_Nm >= 0.0) ||
        !(p.spring_Nm_rad >= 0.0) || !std::isfinite(p.intervention_Nm) || !(p.grasp_stiffness_N_m > 0.0) ||
        !(p.grasp_damping_Ns_m >= 0.0)) {
        error = "door: radius must be in (0.05, 2) m, mass > 0, friction and spring >= 0, grasp stiffness > 0, damping "
                ">= 0";
        return false;
    }
    p_ = p;
    hinge_ = handle_m + Eigen::Vector3d(p.hinge_offset_m[0], p.radius_m + p.hinge_offset_m[1], 0.0);
    // the grasp point is the handle; with the hinge off its place the panel points from the hinge to it
    const Eigen::Vector3d arm_vec = handle_m - hinge_;
    const double L = arm_vec.norm(), I = p.mass_kg * L * L / 12.0;  // rod about its centre
    world.hinged_body = true;
    HingedBody &b = world.body;
    b.hinge_m = hinge_;
    b.axis = Eigen::Vector3d(0, 0, -1);  // positive angle: the handle turns from -y towards -x
    b.com_m = hinge_ + 0.5 * arm_vec;
    b.mass_kg = p.mass_kg;
    b.inertia_kgm2 = Eigen::Matrix3d::Identity() * (I + 1e-4);
    b.friction_Nm = p.friction_Nm;
    // the frame: the door cannot close past 0 (a stop 0.01 rad beyond, so that the limit row is not
    // active, and paid for in the solver, while the closed door rests there); it opens up to 2.5 rad
    b.lo_rad = -0.01;
    b.hi_rad = 2.5;
    world.grasped = p.grasp != GraspKind::None;
    world.grasp.point_m = handle_m;
    world.grasp.compliant = p.grasp == GraspKind::Compliant;
    world.grasp.stiffness_N_m = p.grasp_stiffness_N_m;
    world.grasp.damping_Ns_m = p.grasp_damping_Ns_m;
    return true;
}

void Door::apply(double t_s)
{
    double tau = -p_.spring_Nm_rad * angle_rad();
    if (t_s >= p_.intervention_start_s && t_s < p_.intervention_end_s) tau -= p_.intervention_Nm;
    applied_ = tau;
    engine_->add_hinge_torque(tau);
}

double Door::angle_rad() const { return engine_->hinge_angle_rad(); }
double Door::rate_rad_s() const { return engine_->hinge_rate_rad_s(); }

}  // namespace varimp
