#include "laws/guided_laws.h"

#include <math.h>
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
    if (!positive(p->M_kg, N) || !(p->dt_s > 0.0) || !vi_all_finite(x0_m, N) || (v0_m_s && !vi_all_finite(v0_m_s, N)))
        return VI_E_ARG;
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
    return vi_all_finite(in->x_m, N) && vi_all_finite(in->dx_m_s, N) && vi_all_finite(in->x_r_m, N) &&
           vi_all_finite(in->dx_r_m_s, N);
}

/* ---- adaptive impedance learning ---- */

int vi_adaptive_init(vi_guided_gains *s, const vi_guided_gains *initial)
{
    if (initial) {
        if (!vi_all_finite(initial->K, N * N) || !vi_all_finite(initial->K_v, N * N) || !vi_all_finite(initial->k_p, N))
            return VI_E_ARG;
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

size_t vi_ilc_samples(const vi_ilc_params *p)
{
    const int by_path = p->path_step_m > 0.0;
    if (!(p->dt_s > 0.0) || !(p->T_bar_s >= p->dt_s) || !(p->T_bar_s / p->dt_s < 1e7) || !(p->eta_m_s > 0.0) ||
        !(p->mu_m_s > 0.0) || !(p->path_step_m >= 0.0) || !isfinite(p->path_step_m) || p->hold_steps > 10000000u ||
        (by_path && !(p->path_max_m >= p->path_step_m && p->path_max_m / p->path_step_m < 1e7)))
        return 0;
    return (size_t)ceil(by_path ? p->path_max_m / p->path_step_m : p->T_bar_s / p->dt_s) + 1;
}

int vi_ilc_init_in(vi_ilc_state *s, const vi_ilc_params *p, const vi_ilc_storage *mem)
{
    memset(s, 0, sizeof *s);
    const size_t samples = vi_ilc_samples(p);
    if (!samples) return VI_E_ARG;
    if (!mem->profile || mem->profile_samples < samples ||
        (p->hold_steps && (!mem->ring || mem->ring_steps < p->hold_steps)))
        return VI_E_RANGE;
    s->samples = samples;
    s->profile = mem->profile;
    s->ring = p->hold_steps ? mem->ring : NULL;
    memset(s->profile, 0, samples * sizeof *s->profile);
    if (s->ring) memset(s->ring, 0, p->hold_steps * sizeof *s->ring);
    return VI_OK;
}

void vi_ilc_begin_iteration(vi_ilc_state *s)
{
    s->k = 0;
    s->path_m = 0.0;
    s->ended = 0;
    s->ring_count = 0;
    s->iteration++;
}

/* int_{u0}^{u1} of the unit hat phi(u) = max(0, 1 - |u|), u in node spacings from the node */
static double hat_primitive(double u)
{
    if (u <= -1.0) return 0.0;
    if (u < 0.0) return 0.5 * (u + 1.0) * (u + 1.0);
    if (u < 1.0) return 1.0 - 0.5 * (1.0 - u) * (1.0 - u);
    return 1.0;
}

/* Adds sign x the step's eq. 21 term to the samples it covers: sample k (time), or every node whose hat the
 * path interval [s0, s1] overlaps, weighted by the overlap's integral (path). */
static void apply_term(vi_ilc_state *s, const vi_ilc_params *p, const vi_ilc_term *t, double sign)
{
    if (!(p->path_step_m > 0.0)) {
        if (t->k < s->samples) learn(&s->profile[t->k], t->de, t->x, t->dx, p->A, p->A_v, p->A_p, t->lambda, sign);
        return;
    }
    const double h = p->path_step_m, u0 = t->s0_m / h, u1 = t->s1_m / h;
    const size_t j_hi = (size_t)ceil(u1) < s->samples ? (size_t)ceil(u1) : s->samples - 1;
    for (size_t j = (size_t)floor(u0); j <= j_hi; ++j) {
        double w = hat_primitive(u1 - (double)j) - hat_primitive(u0 - (double)j);
        if (j == 0) w *= 2.0; /* a half hat: one term per pass like the others */
        if (w > 0.0) learn(&s->profile[j], t->de, t->x, t->dx, p->A, p->A_v, p->A_p, t->lambda, sign * w);
    }
}

/* The gains at the current sample: sample k (time) or interpolated between the nodes about s (path). */
static void gains_at(const vi_ilc_state *s, const vi_ilc_params *p, vi_guided_gains *g)
{
    if (!(p->path_step_m > 0.0)) {
        *g = s->profile[s->k < s->samples ? s->k : s->samples - 1];
        return;
    }
    const double u = s->path_m / p->path_step_m;
    const size_t j = (size_t)floor(u);
    if (j + 1 >= s->samples) {
        *g = s->profile[s->samples - 1];
        return;
    }
    const double a = u - (double)j;
    const vi_guided_gains *g0 = &s->profile[j], *g1 = &s->profile[j + 1];
    for (int i = 0; i < N * N; ++i) {
        g->K[i] = (1.0 - a) * g0->K[i] + a * g1->K[i];
        g->K_v[i] = (1.0 - a) * g0->K_v[i] + a * g1->K_v[i];
    }
    for (int i = 0; i < N; ++i) g->k_p[i] = (1.0 - a) * g0->k_p[i] + a * g1->k_p[i];
}

int vi_ilc_step(vi_ilc_state *s, const vi_ilc_params *p, const vi_guided_input *in, vi_guided_output *out)
{
    if (!s->profile) return VI_E_ARG;
    if (!input_finite(in)) {
        memset(out, 0, sizeof *out);
        return VI_E_NONFINITE;
    }
    const int by_path = p->path_step_m > 0.0;
    const double speed = sqrt(in->dx_m_s[0] * in->dx_m_s[0] + in->dx_m_s[1] * in->dx_m_s[1] +
                              in->dx_m_s[2] * in->dx_m_s[2]);
    vi_ilc_term t;
    for (int i = 0; i < N; ++i) {
        const double v = fabs(in->dx_m_s[i]);
        t.de[i] = in->dx_m_s[i] - in->dx_r_m_s[i];
        t.x[i] = in->x_m[i];
        t.dx[i] = in->dx_m_s[i];
        t.lambda[i] = v >= p->mu_m_s ? 1.0 / v : 1.0 / (v + p->eta_m_s);
    }
    t.k = s->k;
    t.s0_m = s->path_m;
    t.s1_m = s->path_m + speed * p->dt_s;
    const int in_T_bar = (double)s->k < p->T_bar_s / p->dt_s + 0.5;
    const int learning = !s->ended && in_T_bar && (by_path ? t.s0_m < p->path_max_m : s->k < s->samples);
    t.learned = learning;
    if (learning) apply_term(s, p, &t, 1.0);
    if (s->ring) { /* every step of the iteration, learned or not, so that a still spell is counted right */
        s->ring[s->ring_next] = t;
        s->ring_next = (s->ring_next + 1) % p->hold_steps;
        if (s->ring_count < p->hold_steps) s->ring_count++;
    }
    vi_guided_gains g;
    gains_at(s, p, &g); /* K^_i: this step's term included (eq. 20) */
    double de[N];
    command(&g, p->K_e, in, de, out);
    s->k++;
    s->path_m = t.s1_m;
    return VI_OK;
}

int vi_ilc_end_iteration(vi_ilc_state *s, const vi_ilc_params *p, size_t still_steps)
{
    const size_t n = still_steps < s->ring_count ? still_steps : s->ring_count;
    for (size_t m = 0; m < n; ++m) {
        s->ring_next = (s->ring_next + p->hold_steps - 1) % p->hold_steps;
        if (s->ring[s->ring_next].learned) apply_term(s, p, &s->ring[s->ring_next], -1.0);
    }
    s->ring_count -= n;
    s->ended = 1;
    return n == still_steps ? VI_OK : VI_E_RANGE;
}
