#include "laws/lqr_gains.h"

#include <cmath>

#include <Eigen/Dense>

#include "common/vi_error.h"
#include "common/vi_finite.h"

namespace {

using Mat2 = Eigen::Matrix2d;
using Vec2 = Eigen::Vector2d;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

constexpr double kMaxRelResidual = 1e-9;

// Symmetric part of a row-major 3x3 and its eigen-decomposition; false unless SPD.
bool spd_eigen(const double Q[9], Vec3 &lambda, Mat3 &V)
{
    const Mat3 q = Eigen::Map<const RowMat3>(Q);
    Eigen::SelfAdjointEigenSolver<Mat3> es;
    es.computeDirect(0.5 * (q + q.transpose()));  // closed form for 3x3: fixed cost, no iteration
    if (es.info() != Eigen::Success) return false;
    lambda = es.eigenvalues();
    V = es.eigenvectors();
    return lambda.minCoeff() > 0.0;
}

void store(const Mat3 &m, double out[9])
{
    Eigen::Map<RowMat3> dst(out);
    dst = m;
}

}  // namespace

extern "C" int vi_lqr_scalar_dare(double dt_s, double s, double *k, double *d, double *rel_residual)
{
    if (!(std::isfinite(dt_s) && dt_s > 0.0 && std::isfinite(s) && s > 0.0)) return VI_E_ARG;
    Mat2 A;
    A << 1.0, dt_s, 0.0, 1.0;
    const Vec2 B(0.5 * dt_s * dt_s, dt_s);
    // Gains depend on q/r only; q = s, r = 1. Structured doubling: A_k -> 0, G_k -> controllability
    // Gramian-like term, H_k -> P, converging quadratically even with every pole near 1.
    Mat2 Ak = A, G = B * B.transpose(), H = Mat2::Zero();
    H(0, 0) = s;
    bool converged = false;
    for (int it = 0; it < 200; ++it) {
        const Mat2 W = Mat2::Identity() + G * H;
        const Mat2 Winv = W.inverse();
        const Mat2 A1 = Ak * Winv * Ak;
        const Mat2 G1 = G + Ak * Winv * G * Ak.transpose();
        const Mat2 H1 = H + Ak.transpose() * H * Winv * Ak;
        const double change = (H1 - H).norm() / H1.norm();
        Ak = A1;
        G = 0.5 * (G1 + G1.transpose());
        H = 0.5 * (H1 + H1.transpose());
        if (change < 1e-14 || Ak.norm() < 1e-300) {
            converged = true;
            break;
        }
    }
    if (!converged || !H.allFinite()) return VI_E_RANGE;
    const Mat2 &P = H;
    const double denom = 1.0 + B.dot(P * B);
    const Eigen::RowVector2d gains = (B.transpose() * P * A) / denom;
    Mat2 Q = Mat2::Zero();
    Q(0, 0) = s;
    const Mat2 riccati = A.transpose() * P * A - (A.transpose() * P * B) * (B.transpose() * P * A) / denom + Q;
    *k = gains(0);
    *d = gains(1);
    if (rel_residual) *rel_residual = (riccati - P).norm() / P.norm();
    return VI_OK;
}

extern "C" int vi_lqr_table_init(vi_lqr_table *t, double dt_s, double s_min, double s_max, int n)
{
    if (!t || !(std::isfinite(dt_s) && dt_s > 0.0) || !(std::isfinite(s_min) && s_min > 0.0) ||
        !(std::isfinite(s_max) && s_max > s_min) || n < 2 || n > VI_LQR_TABLE_MAX_POINTS)
        return VI_E_ARG;
    t->dt_s = dt_s;
    t->n = n;
    t->log_s_min = std::log(s_min);
    t->log_s_step = (std::log(s_max) - t->log_s_min) / (n - 1);
    t->max_rel_residual = 0.0;
    for (int i = 0; i < n; ++i) {
        double k = 0, d = 0, res = 0;
        const int rc = vi_lqr_scalar_dare(dt_s, std::exp(t->log_s_min + i * t->log_s_step), &k, &d, &res);
        if (rc != VI_OK) return rc;
        if (!(res <= kMaxRelResidual) || !(k > 0.0) || !(d > 0.0)) return VI_E_RANGE;
        t->log_k[i] = std::log(k);
        t->log_d[i] = std::log(d);
        if (res > t->max_rel_residual) t->max_rel_residual = res;
    }
    return VI_OK;
}

extern "C" int vi_lqr_table_gains(const vi_lqr_table *t, double s, double *k, double *d)
{
    if (std::isnan(s)) return VI_E_NONFINITE;
    int rc = VI_OK;
    double x = s > 0.0 ? (std::log(s) - t->log_s_min) / t->log_s_step : -1.0;
    if (x < 0.0) {
        x = 0.0;
        rc = VI_E_RANGE;
    }
    if (x > t->n - 1) {
        x = t->n - 1;
        rc = VI_E_RANGE;
    }
    int i = static_cast<int>(x);
    if (i > t->n - 2) i = t->n - 2;
    const double f = x - i;
    *k = std::exp(t->log_k[i] + f * (t->log_k[i + 1] - t->log_k[i]));
    *d = std::exp(t->log_d[i] + f * (t->log_d[i + 1] - t->log_d[i]));
    return rc;
}

extern "C" int vi_lqr_gains(const vi_lqr_table *t, const double Q[9], double r, double K[9], double D[9])
{
    if (!vi_all_finite(Q, 9) || !std::isfinite(r)) return VI_E_NONFINITE;
    Vec3 lambda;
    Mat3 V;
    if (!(r > 0.0) || !spd_eigen(Q, lambda, V)) {
        store(Mat3::Zero(), K);
        store(Mat3::Zero(), D);
        return VI_E_RANGE;
    }
    Vec3 k, d;
    int rc = VI_OK;
    for (int i = 0; i < 3; ++i)
        if (vi_lqr_table_gains(t, lambda(i) / r, &k(i), &d(i)) != VI_OK) rc = VI_E_RANGE;
    store(V * k.asDiagonal() * V.transpose(), K);
    store(V * d.asDiagonal() * V.transpose(), D);
    return rc;
}

extern "C" int vi_impedance_scaled(const double Q[9], double scale, double zeta, double K[9], double D[9])
{
    if (!vi_all_finite(Q, 9) || !std::isfinite(scale) || !std::isfinite(zeta)) return VI_E_NONFINITE;
    Vec3 lambda;
    Mat3 V;
    if (!(scale > 0.0) || !(zeta >= 0.0) || !spd_eigen(Q, lambda, V)) {
        store(Mat3::Zero(), K);
        store(Mat3::Zero(), D);
        return VI_E_RANGE;
    }
    const Vec3 k = scale * lambda;
    store(V * k.asDiagonal() * V.transpose(), K);
    store(V * (2.0 * zeta * k.cwiseSqrt()).asDiagonal() * V.transpose(), D);
    return VI_OK;
}
