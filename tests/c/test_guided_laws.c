/* Paper 2's laws: the admittance reference, the velocity-based baseline and the learning updates by hand;
 * in closed loop on a simulated point mass guided by a simulated human (guided_sim.c) the adaptive law
 * identifies d = 20 x + 4 x' and the iterative law improves over iterations of different lengths. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "guided_sim.h"
#include "laws/guided_laws.h"

static void assert_near(double a, double b, double tol)
{
    if (!(fabs(a - b) <= tol)) fail_msg("%.15g != %.15g (tol %g)", a, b, tol);
}

static void test_admittance_reference_by_hand(void **state)
{
    (void)state;
    const vi_admittance_params p = {{2, 2, 2}, {5, 5, 5}, 1e-3};
    vi_admittance_state s;
    const double x0[3] = {0.1, 0, 0}, f[3] = {10, 0, -5};
    assert_int_equal(vi_admittance_init(&s, &p, x0, NULL), VI_OK);
    double xr[3], vr[3];
    assert_int_equal(vi_admittance_step(&s, &p, f, xr, vr), VI_OK);
    /* x_r = [dt^2 f - M x0 + (B dt + 2M) x0] / (M + B dt) = x0 + dt^2 f / (M + B dt) */
    assert_near(xr[0], 0.1 + 1e-6 * 10 / (2 + 5e-3), 1e-15);
    assert_near(vr[2], 1e-3 * -5 / (2 + 5e-3), 1e-15);
    for (int k = 0; k < 20000; ++k) vi_admittance_step(&s, &p, f, xr, vr);
    assert_near(vr[0], 10.0 / 5.0, 1e-6); /* steady state: B v = f */
    assert_near(vr[1], 0.0, 1e-15);
    const double bad[3] = {NAN, 0, 0};
    assert_int_equal(vi_admittance_step(&s, &p, bad, xr, vr), VI_E_NONFINITE);
    const vi_admittance_params no_mass = {{0, 2, 2}, {5, 5, 5}, 1e-3};
    assert_int_equal(vi_admittance_init(&s, &no_mass, x0, NULL), VI_E_ARG);
}

/* 3x3 determinant and Cramer's rule: an independent solve for the full-inertia recurrence */
static double det3(const double A[9])
{
    return A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) + A[2] * (A[3] * A[7] - A[4] * A[6]);
}

static void cramer3(const double A[9], const double b[3], double x[3])
{
    const double d = det3(A);
    for (int c = 0; c < 3; ++c) {
        double Ac[9];
        memcpy(Ac, A, sizeof Ac);
        for (int r = 0; r < 3; ++r) Ac[3 * r + c] = b[r];
        x[c] = det3(Ac) / d;
    }
}

static void test_admittance_reference_with_a_full_inertia_by_hand(void **state)
{
    (void)state;
    /* the Panda's translational TCP inertia at a typical pose (coupled, anisotropic), B 5 Ns/m */
    const double M[9] = {11.0, -0.2, 1.12, -0.2, 4.3, -0.04, 1.12, -0.04, 5.08};
    const vi_admittance_params p = {{1, 1, 1}, {5, 5, 5}, 1e-3};
    vi_admittance_state s;
    const double x0[3] = {0.1, -0.05, 0.2}, v0[3] = {0.02, 0.01, -0.03}, f[3] = {10, -3, -5};
    assert_int_equal(vi_admittance_init(&s, &p, x0, v0), VI_OK);
    double xr[3], vr[3];
    for (int k = 0; k < 3; ++k) {
        /* (M + B dt) x_r = dt^2 f - M x_r(t - 2dt) + (B dt + 2M) x_r(t - dt) */
        double A[9], b[3], want[3];
        for (int i = 0; i < 3; ++i) {
            b[i] = 1e-6 * f[i];
            for (int j = 0; j < 3; ++j) {
                A[3 * i + j] = M[3 * i + j] + (i == j ? 5e-3 : 0.0);
                b[i] += -M[3 * i + j] * s.x_r2[j] + (2.0 * M[3 * i + j] + (i == j ? 5e-3 : 0.0)) * s.x_r1[j];
            }
        }
        cramer3(A, b, want);
        const double before[3] = {s.x_r1[0], s.x_r1[1], s.x_r1[2]};
        assert_int_equal(vi_admittance_step_inertia(&s, &p, M, f, xr, vr), VI_OK);
        for (int i = 0; i < 3; ++i) {
            assert_near(xr[i], want[i], 1e-14);
            assert_near(vr[i], (want[i] - before[i]) / 1e-3, 1e-10);
        }
    }
    /* diagonal M: the same as the diagonal recurrence */
    const vi_admittance_params pd = {{2, 3, 4}, {5, 6, 7}, 1e-3};
    const double Md[9] = {2, 0, 0, 0, 3, 0, 0, 0, 4};
    vi_admittance_state a, b;
    assert_int_equal(vi_admittance_init(&a, &pd, x0, v0), VI_OK);
    assert_int_equal(vi_admittance_init(&b, &pd, x0, v0), VI_OK);
    double xa[3], va[3], xb[3], vb[3];
    for (int k = 0; k < 100; ++k) {
        vi_admittance_step(&a, &pd, f, xa, va);
        vi_admittance_step_inertia(&b, &pd, Md, f, xb, vb);
    }
    for (int i = 0; i < 3; ++i) assert_near(xa[i], xb[i], 1e-15);
    /* not positive definite, or NaN: refused, the state unchanged */
    const double indefinite[9] = {1, 2, 0, 2, 1, 0, 0, 0, 1}, nan_M[9] = {NAN, 0, 0, 0, 1, 0, 0, 0, 1};
    const vi_admittance_state kept = s;
    assert_int_equal(vi_admittance_step_inertia(&s, &p, indefinite, f, xr, vr), VI_E_ARG);
    assert_int_equal(vi_admittance_step_inertia(&s, &p, nan_M, f, xr, vr), VI_E_NONFINITE);
    assert_memory_equal(&s, &kept, sizeof s);
}

static void test_velocity_law_by_hand(void **state)
{
    (void)state;
    const vi_velocity_law_params p = {{500, 500, 500}, {3, 3, 3}, {50, 50, 50}};
    const double v[3] = {0.1, -1.0, 0.0};
    double u[3];
    assert_int_equal(vi_velocity_law_step(&p, v, u), VI_OK);
    assert_near(u[0], -50.0 * 0.1, 1e-12);               /* 500 e^-0.3 = 370 > c: capped at 50 */
    assert_near(u[1], -500.0 * exp(-3.0) * -1.0, 1e-12); /* 500 e^-3 = 24.9 < c */
    assert_near(u[2], 0.0, 0.0);
}

static void test_adaptive_update_by_hand(void **state)
{
    (void)state;
    const vi_adaptive_params p = {{2, 2, 2}, {3, 3, 3}, {4, 4, 4}, {0.5, 0.5, 0.5}, 0.01};
    vi_guided_gains g;
    vi_adaptive_init(&g, NULL);
    g.K[0] = 10.0; /* K^_xx */
    g.k_p[1] = 1.0;
    const vi_guided_input in = {{0.1, 0.2, 0}, {0.3, 0, 0}, {0, 0, 0}, {0.1, 0.05, 0}};
    vi_guided_output out;
    assert_int_equal(vi_adaptive_step(&g, &p, &in, &out), VI_OK);
    /* e' = (0.2, -0.05, 0); d^ = (10 * 0.1, 1, 0); u = -d^ - 0.5 e' */
    assert_near(out.d_hat_N[0], 1.0, 1e-15);
    assert_near(out.u_N[0], -1.0 - 0.1, 1e-15);
    assert_near(out.u_N[1], -1.0 + 0.025, 1e-15);
    /* K^ += e' x^T A_f dt: K_xy += 0.2 * 0.2 * 2 * 0.01; K_v,xx += 0.2 * 0.3 * 3 * 0.01; k_p,y += 4 * -0.05 * 0.01 */
    assert_near(g.K[1], 0.2 * 0.2 * 2 * 0.01, 1e-15);
    assert_near(g.K[0], 10.0 + 0.2 * 0.1 * 2 * 0.01, 1e-14);
    assert_near(g.K_v[0], 0.2 * 0.3 * 3 * 0.01, 1e-15);
    assert_near(g.k_p[1], 1.0 - 4 * 0.05 * 0.01, 1e-15);
}

/* caller storage (the microcontroller's static arrays): sized by vi_ilc_samples, refused when too small,
 * zeroed on init, and the same law as the heap variant's */
static void test_ilc_in_caller_storage(void **state)
{
    (void)state;
    const vi_ilc_params p = {
        {1, 1, 1}, {0.5, 0.5, 0.5}, {0.2, 0.2, 0.2}, {0.1, 0.1, 0.1}, 1.0, 0.01, 0.005, 1e-3, 0.0, 0.0, 3};
    assert_int_equal(vi_ilc_samples(&p), 6u);
    vi_guided_gains profile[6];
    vi_ilc_term ring[3];
    memset(profile, 0x7f, sizeof profile);
    vi_ilc_state s;
    const vi_ilc_storage small = {profile, 5, ring, 3}, no_ring = {profile, 6, ring, 2}, enough = {profile, 6, ring, 3};
    assert_int_equal(vi_ilc_init_in(&s, &p, &small), VI_E_RANGE);
    assert_int_equal(vi_ilc_init_in(&s, &p, &no_ring), VI_E_RANGE);
    assert_int_equal(vi_ilc_init_in(&s, &p, &enough), VI_OK);
    assert_ptr_equal(s.profile, profile);
    assert_true(profile[5].K[0] == 0.0 && profile[0].k_p[2] == 0.0);
    vi_ilc_params bad = p;
    bad.eta_m_s = 0.0;
    assert_int_equal(vi_ilc_samples(&bad), 0u);
    assert_int_equal(vi_ilc_init_in(&s, &bad, &enough), VI_E_ARG);
}

static void test_ilc_update_guard_and_hold(void **state)
{
    (void)state;
    const vi_ilc_params p = {
        {1, 1, 1}, {0.5, 0.5, 0.5}, {0.2, 0.2, 0.2}, {0.1, 0.1, 0.1}, 1.0, 0.01, 0.005, 1e-3, 0.0, 0.0, 0};
    vi_ilc_state s;
    assert_int_equal(vi_ilc_init(&s, &p), VI_OK);
    assert_int_equal(s.samples, 6u); /* T_bar / dt + 1 */
    vi_ilc_begin_iteration(&s);
    /* |v_x| = 0.2 >= mu: lambda = 5; |v_y| = 0.005 < mu: lambda = 1 / (0.005 + eta) */
    const vi_guided_input in = {{0.1, 0.2, 0}, {0.2, 0.005, 0}, {0, 0, 0}, {0.1, 0.0, 0}};
    vi_guided_output out;
    assert_int_equal(vi_ilc_step(&s, &p, &in, &out), VI_OK);
    const double de_x = 0.1, lam_x = 5.0, lam_y = 1.0 / 1.005;
    assert_near(s.profile[0].K[0], de_x * 0.1 * 1 * lam_x, 1e-15); /* e'_x x_x A lambda_x */
    assert_near(s.profile[0].K[1], de_x * 0.2 * 1 * lam_y, 1e-15); /* e'_x x_y A lambda_y */
    assert_near(s.profile[0].K_v[0], de_x * 0.2 * 0.5 * lam_x, 1e-15);
    assert_near(s.profile[0].k_p[1], 0.2 * lam_y * 0.005, 1e-15); /* A_p lambda_y e'_y */
    /* eq. 20: the command uses K^_i, this step's term included (the first iteration starts from zero) */
    const vi_guided_gains g0 = s.profile[0];
    double want0 = g0.k_p[0];
    for (int j = 0; j < 3; ++j) want0 += g0.K[j] * in.x_m[j] + g0.K_v[j] * in.dx_m_s[j];
    assert_true(want0 > 0.0);
    assert_near(out.d_hat_N[0], want0, 1e-15);
    assert_near(out.u_N[0], -want0 - 0.1 * de_x, 1e-15);
    for (int k = 1; k < 10; ++k) assert_int_equal(vi_ilc_step(&s, &p, &in, &out), VI_OK);
    /* past T_bar the last sample's gains hold and nothing more is learned */
    const double last = s.profile[5].K[0];
    assert_near(last, de_x * 0.1 * lam_x, 1e-15);
    vi_ilc_begin_iteration(&s); /* iteration 2 starts from iteration 1's profile at t = 0, adds its term */
    assert_int_equal(vi_ilc_step(&s, &p, &in, &out), VI_OK);
    assert_near(s.profile[0].K[0], 2.0 * de_x * 0.1 * lam_x, 1e-15); /* learned again on top */
    const vi_guided_gains g1 = s.profile[0];
    double want = g1.k_p[0];
    for (int j = 0; j < 3; ++j) want += g1.K[j] * in.x_m[j] + g1.K_v[j] * in.dx_m_s[j];
    assert_near(out.d_hat_N[0], want, 1e-15);
    assert_near(out.u_N[0], -want - 0.1 * de_x, 1e-15);
    assert_int_equal(s.iteration, 2u);
    vi_ilc_free(&s);
    const vi_ilc_params bad = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, 0.0, 0.01, 1.0, 1e-3, 0.0, 0.0, 0};
    assert_int_equal(vi_ilc_init(&s, &bad), VI_E_ARG); /* eta must be > 0 */
}

static void test_adaptive_identifies_the_field_in_one_trial(void **state)
{
    (void)state;
    /* paper 2, Section V, non-repetitive: a 10 cm circle in 9 s (one trial), d = 20 x + 4 x'. The paper's
     * learning rates are for its own units and robot; these are ours, the same for every condition. */
    const sim_task task = {.radius_m = 0.1, .period_s = 9.0, .duration_s = 9.0};
    const sim_field field = {.k_N_m = 20, .b_Ns_m = 4};
    const vi_adaptive_params ap = {{20000, 20000, 20000}, {2000, 2000, 2000}, {200, 200, 200}, {5, 5, 5}, 1e-3};
    const vi_velocity_law_params vp = {{500, 500, 500}, {3, 3, 3}, {50, 50, 50}}; /* paper 2's a, b, c */
    const sim_result off = sim_run(LAW_OFF, &task, &field, &ap, NULL, &vp);
    const sim_result vel = sim_run(LAW_VELOCITY, &task, &field, &ap, NULL, &vp);
    const sim_result ad = sim_run(LAW_ADAPTIVE, &task, &field, &ap, NULL, &vp);
    printf("circle 10 cm / 9 s, d = 20 x + 4 x': RMS error off %.2f mm, velocity-based %.2f mm, adaptive %.2f mm; "
           "learned disturbance error %.1f %%\n",
           1e3 * off.rms_error_m, 1e3 * vel.rms_error_m, 1e3 * ad.rms_error_m, 100 * ad.rms_d_err_rel);
    assert_true(ad.rms_d_err_rel < 0.10);
    assert_true(ad.rms_error_m < 0.5 * off.rms_error_m);
}

static void test_ilc_path_indexing_by_hand(void **state)
{
    (void)state;
    /* one sample per 1 cm of path, 3 samples; at 0.2 m/s a 1 ms step covers 0.2 mm: weight 0.02 */
    const vi_ilc_params p = {
        {1, 1, 1}, {0.5, 0.5, 0.5}, {0.2, 0.2, 0.2}, {0.1, 0.1, 0.1}, 1.0, 0.01, 10.0, 1e-3, 0.01, 0.02, 0};
    vi_ilc_state s;
    assert_int_equal(vi_ilc_init(&s, &p), VI_OK);
    assert_int_equal(s.samples, 3u); /* path_max / path_step + 1 */
    vi_ilc_begin_iteration(&s);
    const vi_guided_input moving = {{0.1, 0, 0}, {0.2, 0, 0}, {0, 0, 0}, {0.1, 0, 0}};
    vi_guided_output out;
    assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK);
    /* the step covers s = 0 .. 0.2 mm, u = 0 .. 0.02 node spacings: node 0 (a half hat, doubled) gets
     * 2 (Phi(0.02) - Phi(0)) = 2 (1 - 0.98^2 / 2 - 1/2) = 0.0396, node 1 Phi(-0.98) - Phi(-1) = 0.02^2 / 2 */
    const double term = 0.1 * 0.1 * 1 * 5.0; /* e'_x x_x A lambda_x */
    assert_near(s.profile[0].K[0], 0.0396 * term, 1e-15);
    assert_near(s.profile[1].K[0], 0.0002 * term, 1e-15);
    assert_near(s.path_m, 2e-4, 1e-18);
    for (int k = 1; k < 50; ++k) assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK);
    assert_near(s.profile[0].K[0], 1.0 * term, 1e-13); /* 1 cm: node 0's whole (half) hat, one term */
    assert_near(s.profile[1].K[0], 0.5 * term, 1e-13); /* node 1: the rising half of its hat */
    assert_near(s.profile[2].K[0], 0.0, 0.0);
    assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK); /* s = 1 cm: read node 1 */
    assert_near(s.profile[1].K[0], (0.5 + 0.0198) * term, 1e-13);
    const vi_guided_gains g = s.profile[1];
    assert_near(out.d_hat_N[0], g.K[0] * 0.1 + g.K_v[0] * 0.2 + g.k_p[0], 1e-13);
    for (int k = 0; k < 25; ++k) assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK);
    /* s = 1.52 cm: the gains read 52 % of the way from node 1 to node 2, after this step's term */
    assert_near(s.path_m, 0.0152, 1e-15);
    assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK);
    const double u = 0.52;
    const vi_guided_gains a1 = s.profile[1], b1 = s.profile[2];
    assert_near(out.d_hat_N[0],
                ((1 - u) * a1.K[0] + u * b1.K[0]) * 0.1 + ((1 - u) * a1.K_v[0] + u * b1.K_v[0]) * 0.2 +
                    (1 - u) * a1.k_p[0] + u * b1.k_p[0],
                1e-13);
    /* standing still: the path does not advance and nothing is learned */
    const vi_guided_input still = {{0.1, 0, 0}, {0, 0, 0}, {0, 0, 0}, {-0.1, 0, 0}};
    const vi_guided_gains before = s.profile[1];
    for (int k = 0; k < 100; ++k) assert_int_equal(vi_ilc_step(&s, &p, &still, &out), VI_OK);
    assert_memory_equal(&before, &s.profile[1], sizeof before);
    /* a new iteration starts again at the path's beginning, with sample 0's gains */
    vi_ilc_begin_iteration(&s);
    assert_int_equal(vi_ilc_step(&s, &p, &still, &out), VI_OK);
    assert_near(out.d_hat_N[0], s.profile[0].K[0] * 0.1 + s.profile[0].k_p[0], 1e-15);
    vi_ilc_free(&s);
    const vi_ilc_params bad = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, 1.0, 0.01, 1.0, 1e-3, 0.01, 0.001, 0};
    assert_int_equal(vi_ilc_init(&s, &bad), VI_E_ARG); /* path_max below one step */
}

/* Every node of the path profile gets exactly one eq. 21 term per pass, at any TCP speed up to the Panda's
 * rated 1.7 m/s (FCI's Cartesian translation limit): A_p lambda = 1 and e' = 1 make k^_p,x a node's weight. */
static void test_ilc_path_profile_covers_every_node_once_at_any_speed(void **state)
{
    (void)state;
    const double speeds[] = {0.001, 0.01, 0.04, 0.0437, 0.1, 0.5, 1.0, 1.7};
    const double h = 4e-5, L = 0.04;
    for (size_t n = 0; n < sizeof speeds / sizeof *speeds; ++n) {
        const double v = speeds[n];
        const vi_ilc_params p = {{0, 0, 0}, {0, 0, 0}, {v, v, v}, {0, 0, 0}, 1e-6, 1e-6, 600.0, 1e-3, h, 0.05, 0};
        vi_ilc_state s;
        assert_int_equal(vi_ilc_init(&s, &p), VI_OK);
        vi_ilc_begin_iteration(&s);
        const vi_guided_input in = {{0, 0, 0}, {v, 0, 0}, {0, 0, 0}, {v - 1.0, 0, 0}};
        vi_guided_output out;
        const long steps = (long)ceil(L / (v * 1e-3));
        for (long k = 0; k < steps; ++k) assert_int_equal(vi_ilc_step(&s, &p, &in, &out), VI_OK);
        double lo = 1e9, hi = -1e9;
        size_t full = 0;
        for (size_t j = 0; (double)(j + 1) * h <= L; ++j, ++full) {
            lo = fmin(lo, s.profile[j].k_p[0]);
            hi = fmax(hi, s.profile[j].k_p[0]);
        }
        printf("ILC path profile at %.4f m/s: %zu nodes passed, weights %.12f .. %.12f\n", v, full, lo, hi);
        assert_true(full >= 999);
        assert_near(lo, 1.0, 1e-9);
        assert_near(hi, 1.0, 1e-9);
        for (size_t j = (size_t)ceil((s.path_m) / h) + 1; j < s.samples; ++j)
            assert_near(s.profile[j].k_p[0], 0.0, 0.0);
        vi_ilc_free(&s);
    }
}

/* eq. 21 holds K^_(i-1) on (T_i, T_bar]: the terms of the still spell that revealed T_i are taken back,
 * nothing is learned until the next iteration, and then learning goes on (time and path profiles). */
static void test_ilc_holds_the_gains_after_T_i(void **state)
{
    (void)state;
    for (int by_path = 0; by_path <= 1; ++by_path) {
        const vi_ilc_params p = {{1, 1, 1},
                                 {0.5, 0.5, 0.5},
                                 {0.2, 0.2, 0.2},
                                 {0.1, 0.1, 0.1},
                                 0.01,
                                 0.01,
                                 1.0,
                                 1e-3,
                                 by_path ? 1e-5 : 0.0,
                                 0.1,
                                 40};
        vi_ilc_state s;
        assert_int_equal(vi_ilc_init(&s, &p), VI_OK);
        vi_ilc_begin_iteration(&s);
        const vi_guided_input moving = {{0.1, 0.05, 0}, {0.2, 0.1, 0}, {0, 0, 0}, {0.1, 0.0, 0}};
        const vi_guided_input slow = {{0.11, 0.05, 0}, {0.005, 0.002, 0}, {0, 0, 0}, {-0.01, 0.0, 0}};
        vi_guided_output out;
        for (int k = 0; k < 20; ++k) assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK);
        vi_guided_gains *before = calloc(s.samples, sizeof *before);
        assert_non_null(before);
        memcpy(before, s.profile, s.samples * sizeof *before);
        for (int k = 0; k < 30; ++k) assert_int_equal(vi_ilc_step(&s, &p, &slow, &out), VI_OK);
        assert_true(memcmp(before, s.profile, s.samples * sizeof *before) != 0); /* the spell did learn */
        assert_int_equal(vi_ilc_end_iteration(&s, &p, 30), VI_OK);
        double worst = 0.0;
        for (size_t j = 0; j < s.samples; ++j)
            for (int i = 0; i < 9; ++i) {
                worst = fmax(worst, fabs(s.profile[j].K[i] - before[j].K[i]));
                worst = fmax(worst, fabs(s.profile[j].K_v[i] - before[j].K_v[i]));
            }
        assert_true(worst < 1e-15);
        for (int k = 0; k < 30; ++k) assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK);
        for (size_t j = 0; j < s.samples; ++j) assert_near(s.profile[j].K[0], before[j].K[0], 1e-15); /* held */
        vi_ilc_begin_iteration(&s);
        assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK);
        assert_true(s.profile[0].K[0] > before[0].K[0] + 1e-6); /* the next iteration learns again */
        /* a spell that outlasts learning (past T_bar: 1 s here) holds nothing more to take back and is no error */
        for (int k = 0; k < 990; ++k) assert_int_equal(vi_ilc_step(&s, &p, &moving, &out), VI_OK);
        memcpy(before, s.profile, s.samples * sizeof *before);
        for (int k = 0; k < 30; ++k)
            assert_int_equal(vi_ilc_step(&s, &p, &slow, &out), VI_OK); /* 10 learn, 20 past T_bar */
        assert_int_equal(vi_ilc_end_iteration(&s, &p, 30), VI_OK);
        double worst2 = 0.0;
        for (size_t j = 0; j < s.samples; ++j) worst2 = fmax(worst2, fabs(s.profile[j].K[0] - before[j].K[0]));
        assert_true(worst2 < 1e-15);
        vi_ilc_begin_iteration(&s);
        /* a longer spell than the ring holds: what it held is taken back, and the caller is told */
        for (int k = 0; k < 50; ++k) assert_int_equal(vi_ilc_step(&s, &p, &slow, &out), VI_OK);
        assert_int_equal(vi_ilc_end_iteration(&s, &p, 50), VI_E_RANGE);
        free(before);
        vi_ilc_free(&s);
    }
}

static void test_ilc_learns_the_periodic_field_over_iterations_of_different_lengths(void **state)
{
    (void)state;
    /* paper 2, Section V-B: passes of a 5 cm circle (8 s nominal, here 7.4..8.6 s) in
     * d_x = 28 sin^2(160 x) x + 4 sin^2(80 x) x', d_y = 28 cos^2(240 y) y + 4 cos^2(40 y) y'.
     * Parameters are ours (as for the adaptive law; the paper's K_e = 0.1 leaves this 2 kg point mass's
     * error dynamics at 0.4 Hz, below most of the field's content): K_e 20 Ns/m, A 8, A_v = A_p 0.4,
     * mu = eta = 0.02 m/s; the same for both indexings. */
    sim_task task = {.radius_m = 0.05, .iterations = 4, .circle_iterations = 1, .iteration_s = {8.0, 8.6, 7.4, 8.3}};
    const sim_field field = {.paper2_repetitive = 1};
    vi_ilc_params ip = {{8, 8, 8}, {0.4, 0.4, 0.4}, {0.4, 0.4, 0.4}, {20, 20, 20}, 0.02, 0.02, 10.0, 1e-3, 4e-5, 0.5,
                        0};
    const sim_result off = sim_run(LAW_OFF, &task, &field, NULL, &ip, NULL);
    const sim_result by_path = sim_run(LAW_ILC, &task, &field, NULL, &ip, NULL);
    vi_ilc_params by_time_p = ip;
    by_time_p.path_step_m = 0.0;
    const sim_result by_time = sim_run(LAW_ILC, &task, &field, NULL, &by_time_p, NULL);
    for (int i = 4; i < 12; ++i) task.iteration_s[i] = task.iteration_s[i % 4] + 0.1 * (i / 4);
    task.iterations = 12;
    const sim_result long_run = sim_run(LAW_ILC, &task, &field, NULL, &ip, NULL);
    printf("repetitive 5 cm circle x4 (7.4..8.6 s): RMS error off %.2f -> %.2f mm; ILC by path %.2f -> %.2f mm, "
           "learned-disturbance error %.0f %% -> %.0f %% (%.0f %% after 12 passes); ILC by time %.2f -> %.2f mm, "
           "%.0f %% -> %.0f %%\n",
           1e3 * off.rms_first_iter_m, 1e3 * off.rms_last_iter_m, 1e3 * by_path.rms_first_iter_m,
           1e3 * by_path.rms_last_iter_m, 100 * by_path.d_err_first_iter, 100 * by_path.d_err_last_iter,
           100 * long_run.d_err_last_iter, 1e3 * by_time.rms_first_iter_m, 1e3 * by_time.rms_last_iter_m,
           100 * by_time.d_err_first_iter, 100 * by_time.d_err_last_iter);
    assert_true(by_path.d_err_last_iter < 0.5 * by_path.d_err_first_iter); /* it learns the field */
    assert_true(by_path.rms_last_iter_m < 0.6 * by_path.rms_first_iter_m);
    assert_true(long_run.d_err_last_iter < 0.3);                          /* and keeps converging */
    assert_true(by_path.d_err_last_iter < 0.8 * by_time.d_err_last_iter); /* time indexing misplaces it */
    assert_true(off.rms_last_iter_m > 0.95 * off.rms_first_iter_m);       /* without learning nothing improves */
}

static void test_ilc_with_the_papers_parameters_improves_tracking(void **state)
{
    (void)state;
    /* eq. 21 as written (time-indexed) with paper 2's Section V-B parameters K_e 0.1, A 1, A_v = A_p 0.05,
     * eta 1, mu 0.01: tracking improves, the field is learned only partly (see the law's header) */
    const sim_task task = {
        .radius_m = 0.05, .iterations = 4, .circle_iterations = 1, .iteration_s = {8.0, 8.6, 7.4, 8.3}};
    const sim_field field = {.paper2_repetitive = 1};
    const vi_ilc_params ip = {
        {1, 1, 1}, {0.05, 0.05, 0.05}, {0.05, 0.05, 0.05}, {0.1, 0.1, 0.1}, 1.0, 0.01, 10.0, 1e-3, 0.0, 0.0, 0};
    const sim_result il = sim_run(LAW_ILC, &task, &field, NULL, &ip, NULL);
    const sim_result off = sim_run(LAW_OFF, &task, &field, NULL, &ip, NULL);
    printf(
        "paper's parameters, time-indexed: RMS error %.2f -> %.2f mm (control off %.2f mm); learned-disturbance error "
        "%.0f %% -> %.0f %%\n",
        1e3 * il.rms_first_iter_m, 1e3 * il.rms_last_iter_m, 1e3 * off.rms_last_iter_m, 100 * il.d_err_first_iter,
        100 * il.d_err_last_iter);
    /* eq. 20 commands with the current iteration's gains, so the first iteration already learns (2.78 mm here,
     * 3.34 mm when the command lagged an iteration behind) and the drop to the last is smaller than it was */
    assert_true(il.rms_last_iter_m < 0.75 * il.rms_first_iter_m);
    assert_true(il.rms_last_iter_m < 0.6 * off.rms_last_iter_m);
    assert_true(il.d_err_last_iter < 0.8 * il.d_err_first_iter);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_admittance_reference_by_hand),
        cmocka_unit_test(test_admittance_reference_with_a_full_inertia_by_hand),
        cmocka_unit_test(test_velocity_law_by_hand),
        cmocka_unit_test(test_adaptive_update_by_hand),
        cmocka_unit_test(test_ilc_update_guard_and_hold),
        cmocka_unit_test(test_ilc_path_profile_covers_every_node_once_at_any_speed),
        cmocka_unit_test(test_ilc_holds_the_gains_after_T_i),
        cmocka_unit_test(test_adaptive_identifies_the_field_in_one_trial),
        cmocka_unit_test(test_ilc_in_caller_storage),
        cmocka_unit_test(test_ilc_path_indexing_by_hand),
        cmocka_unit_test(test_ilc_learns_the_periodic_field_over_iterations_of_different_lengths),
        cmocka_unit_test(test_ilc_with_the_papers_parameters_improves_tracking),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
