#include "virtual_field.hpp"

#include <cmath>

namespace varimp {

Eigen::Vector3d field_force(const FieldParams &p, const Eigen::Vector3d &x, const Eigen::Vector3d &v)
{
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    if (p.kind == FieldKind::Linear) {
        for (int j = 0; j < 2; ++j) d[j] = p.k_N_m[j] * x[j] + p.b_Ns_m[j] * v[j];
        return d;
    }
    const double sk = std::sin(p.wk_rad_m[0] * x[0]), sb = std::sin(p.wb_rad_m[0] * x[0]);
    const double ck = std::cos(p.wk_rad_m[1] * x[1]), cb = std::cos(p.wb_rad_m[1] * x[1]);
    d[0] = p.k_N_m[0] * sk * sk * x[0] + p.b_Ns_m[0] * sb * sb * v[0];
    d[1] = p.k_N_m[1] * ck * ck * x[1] + p.b_Ns_m[1] * cb * cb * v[1];
    return d;
}

}  // namespace varimp
