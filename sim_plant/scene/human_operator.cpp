#include "human_operator.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "surface_contact.hpp"
#include "virtual_field.hpp"

namespace varimp {

namespace {
constexpr double kTwoPi = 6.283185307179586;
}

void HumanOperator::init(const HumanParams &p, const ContactParams *contact, bool curved_surface,
                         const FieldParams *field)
{
    p_ = p;
    contact_ = contact;
    curved_ = curved_surface;
    std::mt19937_64 rng(p.seed);
    std::normal_distribution<double> eps(0.0, 1.0);
    pass_s_.assign(static_cast<size_t>(p.iterations), p.period_s);
    for (double &T : pass_s_) T = p.period_s * (1.0 + p.timing_variation * std::clamp(eps(rng), -2.0, 2.0));
    K_.setConstant(p.K_h_N_m);
    K_v_.setConstant(p.K_hv_Ns_m);
    if (!p.practised || !field) return;
    // co-contraction: the field's largest divergence along the path, dd_j/dx_j and dd_j/dx'_j (central
    // differences at the target's place and speed at the nominal pace; the periodic field's slope varies
    // along the path, the linear one's is k_j and b_j everywhere)
    const double h = 1e-6;
    Eigen::Vector3d div = Eigen::Vector3d::Zero(), div_v = Eigen::Vector3d::Zero();
    for (int i = 0; i <= 4000; ++i) {
        Eigen::Vector3d x, dx, ddx;
        path(i / 4000.0, x, dx, ddx);
        const Eigen::Vector3d v = dx / p.period_s;
        for (int j = 0; j < 2; ++j) {
            Eigen::Vector3d e = Eigen::Vector3d::Zero();
            e[j] = h;
            div[j] = std::max(div[j], (field_force(*field, x + e, v)[j] - field_force(*field, x - e, v)[j]) / (2 * h));
            div_v[j] = std::max(div_v[j],
                                (field_force(*field, x, v + e)[j] - field_force(*field, x, v - e)[j]) / (2 * h));
        }
    }
    K_ += p.cocontraction * div;
    K_v_ += p.cocontraction * div_v;
}

void HumanOperator::path(double s, Eigen::Vector3d &p, Eigen::Vector3d &dp, Eigen::Vector3d &ddp) const
{
    const double R = p_.size_m, w = kTwoPi;
    p.setZero();
    dp.setZero();
    ddp.setZero();
    switch (p_.target) {
    case TargetShape::Circle:  // centred on the origin, from (R, 0), counter-clockwise
        p << R * std::cos(w * s), R * std::sin(w * s), 0;
        dp << -R * w * std::sin(w * s), R * w * std::cos(w * s), 0;
        ddp << -R * w * w * std::cos(w * s), -R * w * w * std::sin(w * s), 0;
        break;
    case TargetShape::Eight:  // x = R sin(2 pi s), y = R/2 sin(4 pi s), through the origin
        p << R * std::sin(w * s), 0.5 * R * std::sin(2 * w * s), 0;
        dp << R * w * std::cos(w * s), R * w * std::cos(2 * w * s), 0;
        ddp << -R * w * w * std::sin(w * s), -2 * R * w * w * std::sin(2 * w * s), 0;
        break;
    case TargetShape::Arc: {  // out and back on a circle of radius R about the origin, symmetric about +x
        const double span = p_.arc_span_rad;
        const double th = -0.5 * span + span * 0.5 * (1 - std::cos(w * s));
        const double dth = span * 0.5 * w * std::sin(w * s), ddth = span * 0.5 * w * w * std::cos(w * s);
        p << R * std::cos(th), R * std::sin(th), 0;
        dp << -R * std::sin(th) * dth, R * std::cos(th) * dth, 0;
        ddp << -R * (std::cos(th) * dth * dth + std::sin(th) * ddth),
            R * (-std::sin(th) * dth * dth + std::cos(th) * ddth), 0;
        break;
    }
    }
}

Eigen::Vector3d HumanOperator::path_start_m() const { return target(0.0).p_m; }

HumanTarget HumanOperator::target(double t) const
{
    HumanTarget h;
    Eigen::Vector3d dp, ddp;
    double s = 0.0, T = 1.0, tau = t - p_.start_s;
    h.pass = -1;
    bool moving = false;
    if (tau >= 0.0) {
        h.pass = static_cast<int>(pass_s_.size());
        s = 1.0;
        for (size_t i = 0; i < pass_s_.size(); ++i) {
            if (tau < pass_s_[i]) {
                h.pass = static_cast<int>(i);
                s = tau / pass_s_[i];
                T = pass_s_[i];
                moving = true;
                break;
            }
            tau -= pass_s_[i];
            if (tau < p_.pause_s) {
                h.pass = static_cast<int>(i);
                s = 1.0;
                break;
            }
            tau -= p_.pause_s;
        }
    }
    path(s, h.p_m, dp, ddp);
    h.moving = moving;
    h.progress = h.pass < 0 ? 0.0 : std::min<double>(h.pass + s, static_cast<double>(pass_s_.size()));
    h.v_m_s = moving ? Eigen::Vector3d(dp / T) : Eigen::Vector3d::Zero();
    h.a_m_s2 = moving ? Eigen::Vector3d(ddp / (T * T)) : Eigen::Vector3d::Zero();
    if (contact_) {  // on the surface, pressed into it; z' by the chain rule, z'' left to the arm's stiffness
        const SurfacePoint sp = surface_at(*contact_, curved_, h.p_m[0], h.p_m[1]);
        h.p_m[2] = sp.height_m - p_.press_m;
        h.v_m_s[2] = -(sp.normal[0] * h.v_m_s[0] + sp.normal[1] * h.v_m_s[1]) / sp.normal[2];
    }
    return h;
}

Eigen::Vector3d HumanOperator::feedback_N(const HumanTarget &x_h, const Eigen::Vector3d &x,
                                          const Eigen::Vector3d &v) const
{
    return -K_.cwiseProduct(x - x_h.p_m) - K_v_.cwiseProduct(v - x_h.v_m_s);
}

Eigen::Vector3d HumanOperator::force_N(const HumanTarget &x_h, const Eigen::Vector3d &x, const Eigen::Vector3d &v) const
{
    Eigen::Vector3d f = p_.M_h_kg * x_h.a_m_s2 + p_.B_h_Ns_m * x_h.v_m_s + feedback_N(x_h, x, v);
    if (p_.practised) f.head<2>() += p_.feedforward.at(x_h.progress);
    return f;
}

}  // namespace varimp
