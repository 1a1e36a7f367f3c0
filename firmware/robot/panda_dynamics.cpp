#include "robot/panda_dynamics.h"

#include <cmath>

#include <Eigen/Dense>

#include "common/vi_spd.h"

#include "common/vi_error.h"

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using Mat7 = Eigen::Matrix<double, VI_PANDA_DOF, VI_PANDA_DOF>;
using Jac3 = Eigen::Matrix<double, 3, VI_PANDA_DOF>;

struct LinkInertial {
    double mass_kg;
    double com_m[3];   // in the link frame
    double I_kgm2[6];  // about the COM, link axes: ixx ixy ixz iyy iyz izz
};

// Links 1..7 (Gaz et al.); link 7 carries the hand (0.73 kg) and the two 0.015 kg fingers, merged by the
// parallel-axis theorem as sim_plant/models/panda.urdf does (tests/py/test_dynamics.py checks M(q) against
// pinocchio on that URDF).
constexpr LinkInertial kLinks[VI_PANDA_DOF] = {
    {4.970684, {0.003875, 0.002081, -0.04762}, {0.70337, -0.000139, 0.006772, 0.70661, 0.019169, 0.009117}},
    {0.646926, {-0.003141, -0.02872, 0.003495}, {0.007962, -0.003925, 0.010254, 0.02811, 0.000704, 0.025995}},
    {3.228604, {0.027518, 0.039252, -0.066502}, {0.037242, -0.004761, -0.011396, 0.036155, -0.012805, 0.01083}},
    {3.587895, {-0.05317, 0.104419, 0.027454}, {0.025853, 0.007796, -0.001332, 0.019552, 0.008641, 0.028323}},
    {1.225946, {-0.011953, 0.041065, -0.038437}, {0.035549, -0.002117, -0.004037, 0.029474, 0.000229, 0.008627}},
    {1.666555, {0.060149, -0.014117, -0.010517}, {0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433}},
    {1.495522,
     {0.0017208742976286572, 0.0013603544171612294, 0.10021647868369704},
     {0.016481691020087237, 0.0003933922971191777, -0.0007073875020821485, 0.014059085949614442, -0.0010516521895224068,
      0.0066804555566409565}},
};

Mat3 inertia_tensor(const double (&I)[6])
{
    Mat3 t;
    t << I[0], I[1], I[2], I[1], I[3], I[4], I[2], I[4], I[5];
    return t;
}

}  // namespace

// M = sum over links of m Jv_c^T Jv_c + Jw^T (R I R^T) Jw, with Jv_c the Jacobian of the link's COM.
extern "C" void vi_panda_mass_matrix(const double q_rad[VI_PANDA_DOF], double M_out[VI_PANDA_DOF * VI_PANDA_DOF])
{
    double p[3 * VI_PANDA_DOF], R[9 * VI_PANDA_DOF];
    vi_panda_joint_frames(q_rad, p, R);
    Vec3 origin[VI_PANDA_DOF], axis[VI_PANDA_DOF];
    for (int i = 0; i < VI_PANDA_DOF; ++i) {
        origin[i] = Eigen::Map<const Vec3>(p + 3 * i);
        axis[i] = Eigen::Map<const RowMat3>(R + 9 * i).col(2);
    }
    Mat7 M = Mat7::Zero();
    for (int l = 0; l < VI_PANDA_DOF; ++l) {
        const LinkInertial &link = kLinks[l];
        const Mat3 O_R_l = Eigen::Map<const RowMat3>(R + 9 * l);
        const Vec3 com = origin[l] + O_R_l * Eigen::Map<const Vec3>(link.com_m);
        Jac3 Jv = Jac3::Zero(), Jw = Jac3::Zero();
        for (int j = 0; j <= l; ++j) {
            Jv.col(j) = axis[j].cross(com - origin[j]);
            Jw.col(j) = axis[j];
        }
        const Mat3 I_O = O_R_l * inertia_tensor(link.I_kgm2) * O_R_l.transpose();
        M.noalias() += link.mass_kg * Jv.transpose() * Jv + Jw.transpose() * I_O * Jw;
    }
    Eigen::Map<Eigen::Matrix<double, VI_PANDA_DOF, VI_PANDA_DOF, Eigen::RowMajor>> out(M_out);
    out = M;
}

extern "C" int vi_panda_cartesian_inertia(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double Lambda_out[36])
{
    double M_raw[VI_PANDA_DOF * VI_PANDA_DOF], J_raw[6 * VI_PANDA_DOF];
    vi_panda_mass_matrix(q_rad, M_raw);
    vi_panda_jacobian(q_rad, frame, J_raw);
    // A = J M^-1 J^T, the Cartesian mobility: M^-1 J^T one column per Cholesky solve
    double L_M[VI_PANDA_DOF * VI_PANDA_DOF], A[36], L_A[36];
    const int M_spd = vi_chol(M_raw, VI_PANDA_DOF, L_M);
    double MinvJt[VI_PANDA_DOF][6];
    for (int c = 0; c < 6 && M_spd; ++c) {
        double x[VI_PANDA_DOF];
        for (int i = 0; i < VI_PANDA_DOF; ++i) x[i] = J_raw[c * VI_PANDA_DOF + i];
        vi_chol_solve(L_M, VI_PANDA_DOF, x);
        for (int i = 0; i < VI_PANDA_DOF; ++i) MinvJt[i][c] = x[i];
    }
    double diag_max = 0.0;
    for (int r = 0; r < 6 && M_spd; ++r)
        for (int c = 0; c < 6; ++c) {
            double s = 0.0;
            for (int i = 0; i < VI_PANDA_DOF; ++i) s += J_raw[r * VI_PANDA_DOF + i] * MinvJt[i][c];
            A[6 * r + c] = s;
            if (r == c && s > diag_max) diag_max = s;
        }
    // near a singularity A loses rank and Lambda grows without bound along the lost direction
    const double floor = 1e-9 * diag_max;
    int ok = M_spd && vi_chol(A, 6, L_A);
    for (int i = 0; i < 6 && ok; ++i) ok = L_A[7 * i] > std::sqrt(floor);
    if (!ok) {
        for (int i = 0; i < 36; ++i) Lambda_out[i] = 0.0;
        return VI_E_ARG;
    }
    vi_chol_inverse(L_A, 6, Lambda_out);
    return VI_OK;
}

namespace {

using Mat7R = Eigen::Matrix<double, VI_PANDA_DOF, VI_PANDA_DOF, Eigen::RowMajor>;
using Vec7 = Eigen::Matrix<double, VI_PANDA_DOF, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6R = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;
using Jac6R = Eigen::Matrix<double, 6, VI_PANDA_DOF, Eigen::RowMajor>;

constexpr double kDiffStep = 1e-6;  // [rad] along a unit direction: central-difference error ~1e-12, rounding ~1e-10

Mat7R mass_at(const Vec7 &q)
{
    Mat7R M;
    vi_panda_mass_matrix(q.data(), M.data());
    return M;
}

// d/ds M(q + s u) at s = 0 (central difference, the step scaled to u's length)
Mat7R mass_derivative(const Vec7 &q, const Vec7 &u)
{
    const double n = u.norm();
    if (!(n > 0.0)) return Mat7R::Zero();
    const double h = kDiffStep / n;
    return (mass_at(q + h * u) - mass_at(q - h * u)) / (2.0 * h);
}

// C(q, dq) w in the Christoffel form
Vec7 coriolis_times(const Vec7 &q, const Vec7 &dq, const Vec7 &w)
{
    Vec7 grad;
    for (int i = 0; i < VI_PANDA_DOF; ++i) {
        Vec7 e = Vec7::Zero();
        e[i] = kDiffStep;
        grad[i] = (dq.dot(mass_at(q + e) * w) - dq.dot(mass_at(q - e) * w)) / (2.0 * kDiffStep);
    }
    return 0.5 * (mass_derivative(q, dq) * w + mass_derivative(q, w) * dq - grad);
}

// x <- M^-1 x for the Cholesky factor L of M
Vec7 solve_mass(const double L[VI_PANDA_DOF * VI_PANDA_DOF], Vec7 x)
{
    vi_chol_solve(L, VI_PANDA_DOF, x.data());
    return x;
}

}  // namespace

extern "C" int vi_panda_task_feedforward(const double q_rad[VI_PANDA_DOF], const double dq_rad_s[VI_PANDA_DOF],
                                         vi_panda_frame frame, const double v_d[6], const double a_d[6], double F_ff[6])
{
    Eigen::Map<Vec6> F(F_ff);
    F.setZero();
    Mat6R Lambda;
    if (vi_panda_cartesian_inertia(q_rad, frame, Lambda.data()) != VI_OK) return VI_E_ARG;
    const Eigen::Map<const Vec7> q(q_rad), dq(dq_rad_s);
    const Eigen::Map<const Vec6> vd(v_d), ad(a_d);
    const Mat7R M = mass_at(q);
    double L[VI_PANDA_DOF * VI_PANDA_DOF];
    if (!vi_chol(M.data(), VI_PANDA_DOF, L)) return VI_E_ARG;
    Jac6R J;
    vi_panda_jacobian(q_rad, frame, J.data());
    const Vec7 w = solve_mass(L, J.transpose() * (Lambda * vd));  // Jbar v_d
    Vec6 Jdot_w = Vec6::Zero();
    const double n = dq.norm();
    if (n > 0.0) {  // Jdot = d/ds J(q + s dq)
        const double h = kDiffStep / n;
        const Vec7 qp = q + h * dq, qm = q - h * dq;
        Jac6R Jp, Jm;
        vi_panda_jacobian(qp.data(), frame, Jp.data());
        vi_panda_jacobian(qm.data(), frame, Jm.data());
        Jdot_w = (Jp - Jm) * w / (2.0 * h);
    }
    F = Lambda * (ad + J * solve_mass(L, coriolis_times(q, dq, w)) - Jdot_w);
    return VI_OK;
}
