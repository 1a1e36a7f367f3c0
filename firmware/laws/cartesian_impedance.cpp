#include "laws/cartesian_impedance.h"

#include <cmath>

#include <Eigen/Dense>

#include "common/vi_error.h"
#include "common/vi_finite.h"
#include "robot/panda_kinematics.h"

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec7 = Eigen::Matrix<double, 7, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;
using Jac = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;

template <size_t N> bool finite(const double (&a)[N]) { return vi_all_finite(a, N); }

}  // namespace

extern "C" int vi_impedance_step(const vi_impedance_params *p, const vi_impedance_input *in, vi_impedance_output *out)
{
    *out = vi_impedance_output{};
    if (!finite(in->q_rad) || !finite(in->dq_rad_s) || !finite(in->O_p_d_m) || !finite(in->O_R_d) ||
        !finite(in->O_v_d) || !finite(in->O_F_ff) || !finite(in->K) || !finite(in->D) || !finite(p->q_ns_rad) ||
        !std::isfinite(p->k_ns_Nm_rad) || !std::isfinite(p->d_ns_Nms_rad) || !std::isfinite(p->pinv_damping))
        return VI_E_NONFINITE;

    vi_panda_fk_jacobian(in->q_rad, VI_PANDA_TCP, out->O_p_m, out->O_R, out->O_J);
    const Eigen::Map<const Jac> J(out->O_J);
    const Eigen::Map<const Vec7> q(in->q_rad), dq(in->dq_rad_s), q_ns(p->q_ns_rad);

    Eigen::Map<Vec6> e(out->e), v_err(out->v_err), F(out->O_F);
    for (int i = 0; i < 3; ++i) e(i) = in->O_p_d_m[i] - out->O_p_m[i];
    vi_orientation_error(in->O_R_d, out->O_R, out->e + 3);
    v_err = Eigen::Map<const Vec6>(in->O_v_d) - J * dq;
    F = Eigen::Map<const Vec6>(in->O_F_ff) + Eigen::Map<const Mat6>(in->D) * v_err + Eigen::Map<const Mat6>(in->K) * e;

    // nullspace projection (I - J^T J#^T) tau0 with the damped pseudo-inverse J# = J^T (J J^T + l^2 I)^-1,
    // applied to the vector: tau0 - J^T (J J^T + l^2 I)^-1 J tau0 (no 7x7 projector is formed)
    const Mat6 JJt = J * J.transpose() + p->pinv_damping * p->pinv_damping * Mat6::Identity();
    const Vec7 tau0 = p->k_ns_Nm_rad * (q_ns - q) - p->d_ns_Nms_rad * dq;
    const Vec7 tau_ns = tau0 - J.transpose() * JJt.ldlt().solve(J * tau0);
    Eigen::Map<Vec7>(out->tau_Nm) = J.transpose() * F + tau_ns;
    return VI_OK;
}
