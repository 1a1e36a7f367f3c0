#include "surface_contact.hpp"

#include <algorithm>
#include <cmath>

namespace varimp {

SurfacePoint surface_at(const ContactParams &p, bool curved, double x, double y)
{
    constexpr double kTwoPi = 6.283185307179586;
    double z = p.offset_m, dzdx = 0.0, dzdy = 0.0;
    if (curved) {  // a cylinder of radius R along y, its top at the origin (the path stays within |x| < R)
        const double R = p.curvature_radius_m, xc = std::clamp(x, -0.999 * R, 0.999 * R),
                     r = std::sqrt(R * R - xc * xc);
        z -= R - r;
        dzdx = -xc / r;
    }
    if (p.roughness_m > 0.0) {
        const double w = kTwoPi / p.roughness_wavelength_m, sx = std::sin(w * x), sy = std::sin(w * y);
        z += p.roughness_m * sx * sy;
        dzdx += p.roughness_m * w * std::cos(w * x) * sy;
        dzdy += p.roughness_m * w * sx * std::cos(w * y);
    }
    return {z, Eigen::Vector3d(-dzdx, -dzdy, 1.0).normalized()};
}

Eigen::Vector3d contact_force(const ContactParams &p, bool curved, const Eigen::Vector3d &x, const Eigen::Vector3d &v,
                              double t, double *depth_m)
{
    constexpr double kTwoPi = 6.283185307179586;
    const SurfacePoint s = surface_at(p, curved, x[0], x[1]);
    const double depth = (s.height_m - x[2]) * s.normal[2];  // along the normal, to first order
    if (depth_m) *depth_m = depth;
    if (depth <= 0.0) return Eigen::Vector3d::Zero();
    const double vn = v.dot(s.normal);
    const double Fn = std::max(0.0, p.stiffness_N_m * depth - p.damping_Ns_m * vn);
    const Eigen::Vector3d vt = v - vn * s.normal;
    const double drag = p.drag_Ns_m + p.mu * Fn / std::sqrt(vt.squaredNorm() + p.v_eps_m_s * p.v_eps_m_s);
    // the tool's vibration rotates in the tangent plane (two tangent directions orthogonal to the normal)
    const Eigen::Vector3d t1 = s.normal.cross(Eigen::Vector3d::UnitY()).normalized(), t2 = s.normal.cross(t1);
    const double ph = kTwoPi * p.tool_frequency_Hz * t;
    return Fn * s.normal - drag * vt + p.tool_amplitude_N * (std::cos(ph) * t1 + std::sin(ph) * t2);
}

}  // namespace varimp
