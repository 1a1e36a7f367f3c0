#include "laws/gmr.h"

#include <cmath>

#include <Eigen/Dense>

#include "common/vi_spd.h"

#include "common/vi_error.h"
#include "common/vi_finite.h"

namespace {

constexpr double kLog2Pi = 1.8378770664093454836;
constexpr int kMaxIn = VI_GMR_MAX_INPUT, kOut = VI_GMR_OUTPUT, kMaxJoint = VI_GMR_MAX_JOINT;

// Dynamic sizes bounded at compile time: Eigen keeps them on the stack, never on the heap.
using MatJ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, kMaxJoint, kMaxJoint>;
using MatX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, kMaxIn, kMaxIn>;
using MatYX = Eigen::Matrix<double, kOut, Eigen::Dynamic, Eigen::RowMajor, kOut, kMaxIn>;
using VecX = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxIn, 1>;
using Vec6 = Eigen::Matrix<double, kOut, 1>;
using Mat3 = Eigen::Matrix3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

}  // namespace

extern "C" int vi_gmr_init(vi_gmr_model *m, const vi_gmr_params *p, int *bad_component)
{
    if (bad_component) *bad_component = -1;
    if (!m || !p || p->components < 1 || p->components > VI_GMR_MAX_COMPONENTS || p->input_dim < 1 ||
        p->input_dim > VI_GMR_MAX_INPUT)
        return VI_E_ARG;
    if (!(std::isfinite(p->l_diag_min) && p->l_diag_min > 0.0) || !(std::isfinite(p->cond_max) && p->cond_max >= 1.0) ||
        !(std::isfinite(p->eig_max) && p->eig_max > p->l_diag_min * p->l_diag_min))
        return VI_E_ARG;
    const int din = p->input_dim, dj = din + kOut;
    double weight_sum = 0.0;
    *m = vi_gmr_model{};
    m->components = p->components;
    m->input_dim = din;
    m->l_diag_min = p->l_diag_min;
    m->cond_max = p->cond_max;
    m->eig_max = p->eig_max;
    for (int k = 0; k < p->components; ++k) {
        if (bad_component) *bad_component = k;
        if (!std::isfinite(p->weight[k])) return VI_E_NONFINITE;
        if (!(p->weight[k] > 0.0)) return VI_E_RANGE;
        weight_sum += p->weight[k];
        MatJ S(dj, dj);
        for (int i = 0; i < dj; ++i) {
            if (!std::isfinite(p->mean[k][i])) return VI_E_NONFINITE;
            for (int j = 0; j < dj; ++j) {
                S(i, j) = p->cov[k][i * dj + j];
                if (!std::isfinite(S(i, j))) return VI_E_NONFINITE;
            }
        }
        if (!S.isApprox(S.transpose(), 1e-12)) return VI_E_RANGE;
        double L[kMaxJoint * kMaxJoint];
        if (!vi_chol(S.data(), dj, L)) return VI_E_RANGE;  // the joint covariance must be SPD
        const MatX Sxx = S.topLeftCorner(din, din);
        const MatYX Syx = S.bottomLeftCorner(kOut, din);
        if (!vi_chol(Sxx.data(), din, L)) return VI_E_RANGE;
        MatX Sxx_inv(din, din);
        vi_chol_inverse(L, din, Sxx_inv.data());
        const MatYX A = Syx * Sxx_inv;
        double log_det = 0.0;
        for (int i = 0; i < din; ++i) log_det += 2.0 * std::log(L[i * din + i]);
        m->log_norm[k] = std::log(p->weight[k]) - 0.5 * log_det - 0.5 * din * kLog2Pi;
        for (int i = 0; i < din; ++i) {
            m->mu_x[k][i] = p->mean[k][i];
            for (int j = 0; j < din; ++j) m->sxx_inv[k][i * din + j] = Sxx_inv(i, j);
        }
        for (int i = 0; i < kOut; ++i) {
            m->mu_y[k][i] = p->mean[k][din + i];
            for (int j = 0; j < din; ++j) m->regress[k][i * din + j] = A(i, j);
        }
    }
    if (bad_component) *bad_component = -1;
    if (!(std::fabs(weight_sum - 1.0) <= 1e-9)) return VI_E_RANGE;
    return VI_OK;
}

namespace {

// Weights h_k(x) (max-shifted log-sum-exp) and the regression y(x).
void regress(const vi_gmr_model *m, const double *x_in, Vec6 &y, double *h_out)
{
    const int din = m->input_dim;
    const Eigen::Map<const VecX> x(x_in, din);
    double log_w[VI_GMR_MAX_COMPONENTS];
    double log_w_max = -HUGE_VAL;  // HUGE_VAL is a double (INFINITY a float)
    for (int k = 0; k < m->components; ++k) {
        const VecX dx = x - Eigen::Map<const VecX>(m->mu_x[k], din);
        const Eigen::Map<const MatX> Sinv(m->sxx_inv[k], din, din);
        log_w[k] = m->log_norm[k] - 0.5 * dx.dot(Sinv * dx);
        if (log_w[k] > log_w_max) log_w_max = log_w[k];
    }
    double sum = 0.0;
    for (int k = 0; k < m->components; ++k) sum += (log_w[k] = std::exp(log_w[k] - log_w_max));
    y.setZero();
    for (int k = 0; k < m->components; ++k) {
        const double h = log_w[k] / sum;
        if (h_out) h_out[k] = h;
        const VecX dx = x - Eigen::Map<const VecX>(m->mu_x[k], din);
        const Eigen::Map<const MatYX> A(m->regress[k], kOut, din);
        y += h * (Eigen::Map<const Vec6>(m->mu_y[k]) + A * dx);
    }
}

}  // namespace

extern "C" int vi_gmr_regress(const vi_gmr_model *m, const double *x, double y_out[VI_GMR_OUTPUT])
{
    if (!vi_all_finite(x, static_cast<size_t>(m->input_dim))) return VI_E_NONFINITE;
    Vec6 y;
    regress(m, x, y, nullptr);
    Eigen::Map<Vec6>(y_out, kOut) = y;
    return VI_OK;
}

extern "C" int vi_gmr_cds(const vi_gmr_model *m, const double *x, double cds[9], double *h_out)
{
    if (!vi_all_finite(x, static_cast<size_t>(m->input_dim))) return VI_E_NONFINITE;
    Vec6 y;
    regress(m, x, y, h_out);
    Mat3 L = Mat3::Zero();
    L(0, 0) = y(0);
    L(1, 0) = y(1);
    L(1, 1) = y(2);
    L(2, 0) = y(3);
    L(2, 1) = y(4);
    L(2, 2) = y(5);
    for (int i = 0; i < 3; ++i) L(i, i) = std::fmax(L(i, i), m->l_diag_min);
    const Mat3 C = L * L.transpose();
    Eigen::SelfAdjointEigenSolver<Mat3> es;
    es.computeDirect(C);  // closed form for 3x3: fixed cost, no iteration
    const Eigen::Vector3d raw = es.eigenvalues();
    Eigen::Vector3d lambda = raw.cwiseMin(m->eig_max);
    lambda = lambda.cwiseMax(lambda.maxCoeff() / m->cond_max);
    Eigen::Map<RowMat3> out(cds);
    if (lambda == raw)
        out = C;  // inside the bounds: L L^T exactly, no round trip through the eigenbasis
    else
        out = es.eigenvectors() * lambda.asDiagonal() * es.eigenvectors().transpose();
    return VI_OK;
}
