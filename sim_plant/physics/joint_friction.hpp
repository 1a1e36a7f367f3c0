// Joint friction torques acting on the plant's joints (scene.hpp, JointFrictionParams): none, viscous, or
// Gaz et al.'s identified model. The sign is that of a torque on the joint (it opposes motion).
#pragma once

#include "scene.hpp"

namespace varimp {

void joint_friction(const JointFrictionParams &p, int dof, const double *dq_rad_s, double *tau_Nm);

}  // namespace varimp
