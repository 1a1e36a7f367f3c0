// Tool contact with a surface for paper 2's carving (flat hard board) and grinding (rough curved surface)
// tasks: the force on the TCP from its task position x [m], velocity v [m/s] and time t [s]. The model and
// its parameters are in scene.hpp (ContactParams); `curved` selects the grinding bump.
#pragma once

#include <Eigen/Dense>

#include "scene.hpp"

namespace varimp {

struct SurfacePoint {
    double height_m;         // z_s(x, y) in task coordinates
    Eigen::Vector3d normal;  // unit, pointing out of the material (+z side)
};

SurfacePoint surface_at(const ContactParams &p, bool curved, double x_m, double y_m);

// Force of the surface and the tool on the TCP [N]; depth_m receives the penetration (<= 0: no contact).
Eigen::Vector3d contact_force(const ContactParams &p, bool curved, const Eigen::Vector3d &x_m,
                              const Eigen::Vector3d &v_m_s, double t_s, double *depth_m);

}  // namespace varimp
