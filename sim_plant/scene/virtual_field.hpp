// Paper 2's virtual disturbance fields (Section V; parameters and forms in scene.hpp, FieldParams):
// the force d [N] on the TCP from its task position x [m] and velocity v [m/s]; d_z = 0.
#pragma once

#include <Eigen/Dense>

#include "scene.hpp"

namespace varimp {

Eigen::Vector3d field_force(const FieldParams &p, const Eigen::Vector3d &x_m, const Eigen::Vector3d &v_m_s);

}  // namespace varimp
