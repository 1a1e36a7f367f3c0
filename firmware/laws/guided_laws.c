#include "laws/guided_laws.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/vi_error.h"
#include "common/vi_finite.h"

enum { N = VI_GUIDED_DIM };

static int positive(const double *v, int n)
{
    for (int i = 0; i < n; ++i)
        if (!(v[i] > 0.0) || !isfinite(v[i])) return 0;
    return 1;
}

/* ---- admittance reference ---- */

int vi_admittance_init(vi_admittance_state *s, const vi_admittance_params *p, const double x0_m[N],
                       const double v0_m_s[N])
{
    if (!positive(p->M_kg, N) || !(p->dt_s > 0.0) || !vi_all_finite(x0_m, N) || (v0_m_s && !vi_all_finite(v0_m_s, N))) return VI_E_ARG;
    for (int i = 0; i < N; ++i) {
        if (!(p->B_Ns_m[i] >= 0.0) || !isfinite(p->B_Ns_m[i])) return VI_E_ARG;
        s->x_r1[i] = x0_m[i];
        s->x_r2[i] = x0_m[i] - (v0_m_s ? v0_m_s[i] * p->dt_s : 0.0);
    }
    return VI_OK;
}

/* Solves A y = b for a symmetric positive definite 3x3 A (Cholesky); 0 when A is not SPD. */
static int solve_spd3(const double A[9], const double b[3], double y[3])
{
    double L[9] = {0};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j <= i; ++j) {
            double sum = A[3 * i + j];
            for (int k = 0; k < j; ++k) sum -= L[3 * i + k] * L[3 * j + k];
            if (i == j) {
                if (!(sum > 0.0)) return 0;
                L[3 * i + i] = sqrt(sum);
            } else {
                L[3 * i + j] = sum / L[3 * j + j];
            }
        }
    double z[3];
    for (int i = 0; i < 3; ++i) {
        double sum = b[i];
        for (int k = 0; k < i; ++k) sum -= L[3 * i + k] * z[k];
        z[i] = sum / L[3 * i + i];
    }
    for (int i = 2; i >= 0; --i) {
        double sum = z[i];
        for (int k = i + 1; k < 3; ++k) sum -= L[3 * k + i] * y[k];
        y[i] = sum / L[3 * i + i];
    }
    return 1;
}

int vi_admittance_step_inertia(vi_admittance_state *s, const vi_admittance_params *p, const double M_kg[N * N],
                               const double f_h_N[N], double x_r_m[N], double dx_r_m_s[N])
{
    if (!vi_all_finite(f_h_N, N) || !vi_all_finite(M_kg, N * N)) return VI_E_NONFINITE;
    const double dt = p->dt_s;
    double A[N * N], rhs[N], x[N];
    for (int i = 0; i < N; ++i) {
        rhs[i] = dt * dt * f_h_N[i] + p->B_Ns_m[i] * dt * s->x_r1[i];
        for (int j = 0; j < N; ++j) {
            const double M = 0.5 * (M_kg[N * i + j] + M_kg[N * j + i]);
            A[N * i + j] = M + (i == j ? p->B_Ns_m[i] * dt : 0.0);
            rhs[i] += M * (2.0 * s->x_r1[j] - s->x_r2[j]);
        }
    }
    if (!solve_spd3(A, rhs, x)) return VI_E_ARG;
    for (int i = 0; i < N; ++i) {
        dx_r_m_s[i] = (x[i] - s->x_r1[i]) / dt;
        x_r_m[i] = x[i];
        s->x_r2[i] = s->x_r1[i];
        s->x_r1[i] = x[i];
    }
    return VI_OK;
}

int vi_admittance_step(vi_admittance_state *s, const vi_admittance_params *p, const double f_h_N[N], double x_r_m[N],
                       double dx_r_m_s[N])
{
    const double M[N * N] = {p->M_kg[0], 0, 0, 0, p->M_kg[1], 0, 0, 0, p->M_kg[2]};
    return vi_admittance_step_inertia(s, p, M, f_h_N, x_r_m, dx_r_m_s);
}

/* ---- velocity-based baseline ---- */

int vi_velocity_law_step(const vi_velocity_law_params *p, const double dx_m_s[N], double u_N[N])
{
    if (!vi_all_finite(dx_m_s, N)) return VI_E_NONFINITE;
    for (int i = 0; i < N; ++i) u_N[i] = -fmin(p->a[i] * exp(-p->b[i] * fabs(dx_m_s[i])), p->c[i]) * dx_m_s[i];
    return VI_OK;
}

/* ---- shared by the adaptive and the iterative law ---- */

/* u = -K x - K_v x' - k_p - K_e e' and d^ = K x + K_v x' + k_p, with e' = x' - x_r' into de. */
static void command(const vi_guided_gains *g, const double K_e[N], const vi_guided_input *in, double de[N],
                    vi_guided_output *out)
{
    for (int i = 0; i < N; ++i) {
        double d = g->k_p[i];
        for (int j = 0; j < N; ++j) d += g->K[N * i + j] * in->x_m[j] + g->K_v[N * i + j] * in->dx_m_s[j];
        de[i] = in->dx_m_s[i] - in->dx_r_m_s[i];
        out->d_hat_N[i] = d;
        out->u_N[i] = -d - K_e[i] * de[i];
    }
}

/* g += scale * (e' x^T A_x W, e' x'^T A_v W, A_p W e'), W = diag(w) */
static void learn(vi_guided_gains *g, const double de[N], const double x[N], const double dx[N], const double A_x[N],
                  const double A_v[N], const double A_p[N], const double w[N], double scale)
{
    for (int i = 0; i < N; ++i) {
        for (int j = 0; j < N; ++j) {
            g->K[N * i + j] += scale * de[i] * x[j] * A_x[j] * w[j];
            g->K_v[N * i + j] += scale * de[i] * dx[j] * A_v[j] * w[j];
        }
        g->k_p[i] += scale * A_p[i] * w[i] * de[i];
    }
}

static int input_finite(const vi_guided_input *in)
{
    return vi_all_finite(in->x_m, N) && vi_all_finite(in->dx_m_s, N) && vi_all_finite(in->x_r_m, N) && vi_all_finite(in->dx_r_m_s, N);
}

/* ---- adaptive impedance learning ---- */

int vi_adaptive_init(vi_guided_gains *s, const vi_guided_gains *initial)
{
    if (initial) {
        if (!vi_all_finite(initial->K, N * N) || !vi_all_finite(initial->K_v, N * N) || !vi_all_finite(initial->k_p, N)) return VI_E_ARG;
        *s = *initial;
    } else {
        memset(s, 0, sizeof *s);
    }
    return VI_OK;
}

int vi_adaptive_step(vi_guided_gains *s, const vi_adaptive_params *p, const vi_guided_input *in, vi_guided_output *out)
{
    if (!input_finite(in)) {
        memset(out, 0, sizeof *out);
        return VI_E_NONFINITE;
    }
    double de[N];
    command(s, p->K_e, in, de, out);
    static const double ones[N] = {1.0, 1.0, 1.0};
    learn(s, de, in->x_m, in->dx_m_s, p->A_f, p->A_d, p->A_c, ones, p->dt_s);
    return VI_OK;
}

/* ---- iterative impedance learning ---- */

int vi_ilc_init(vi_ilc_state *s, const vi_ilc_params *p)
{
    memset(s, 0, sizeof *s);
    const int by_path = p->path_step_m > 0.0;
    if (!(p->dt_s > 0.0) || !(p->T_bar_s >= p->dt_s) || !(p->T_bar_s / p->dt_s < 1e7) || !(p->eta_m_s > 0.0) ||
        !(p->mu_m_s > 0.0) || !(p->path_step_m >= 0.0) || !isfinite(p->path_step_m) ||
        (by_path && !(p->path_max_m >= p->path_step_m && p->path_max_m / p->path_step_m < 1e7)))
        return VI_E_ARG;
    s->samples = (size_t)ceil(by_path ? p->path_max_m / p->path_step_m : p->T_bar_s / p->dt_s) + 1;
    s->profile = calloc(s->samples, sizeof *s->profile);
    if (!s->profile) {
        s->samples = 0;
        return VI_E_SYS;
    }
    return VI_OK;
}

void vi_ilc_free(vi_ilc_state *s)
{
    free(s->profile);
    memset(s, 0, sizeof *s);
}

void vi_ilc_begin_iteration(vi_ilc_state *s)
{
    s->k = 0;
    s->path_m = 0.0;
    s->iteration++;
}

int vi_ilc_step(vi_ilc_state *s, const vi_ilc_params *p, const vi_guided_input *in, vi_guided_output *out)
{
    if (!s->profile) return VI_E_ARG;
    if (!input_finite(in)) {
        memset(out, 0, sizeof *out);
        return VI_E_NONFINITE;
    }
    const int by_path = p->path_step_m > 0.0;
    const size_t j = by_path ? (size_t)(s->path_m / p->path_step_m) : s->k;
    const int learning = j < s->samples && (!by_path || (double)s->k < p->T_bar_s / p->dt_s + 0.5);
    vi_guided_gains *g = &s->profile[j < s->samples ? j : s->samples - 1];
    double de[N];
    command(g, p->K_e, in, de, out);  /* gains of the previous iteration here */
    const double speed = sqrt(in->dx_m_s[0] * in->dx_m_s[0] + in->dx_m_s[1] * in->dx_m_s[1] + in->dx_m_s[2] * in->dx_m_s[2]);
    if (learning) {
        double lambda[N];
        for (int i = 0; i < N; ++i) {
            const double v = fabs(in->dx_m_s[i]);
            lambda[i] = v >= p->mu_m_s ? 1.0 / v : 1.0 / (v + p->eta_m_s);
        }
        learn(g, de, in->x_m, in->dx_m_s, p->A, p->A_v, p->A_p, lambda, by_path ? speed * p->dt_s / p->path_step_m : 1.0);
    }
    s->k++;
    s->path_m += speed * p->dt_s;
    return VI_OK;
}
