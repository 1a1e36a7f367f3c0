/* The guided step (firmware/core/guided_step.h): the law's force is eq. 24 of the TCP velocity by hand,
 * iterations are counted by paper 2's rule (still for iteration_still_s ends one, moving begins the next),
 * a force beyond the bound is refused and flagged, the transparent base puts no spring on the TCP, eq. 5
 * runs on the arm's own inertia (the 3x3 block of Lambda(q)), and the law acts only along its axes. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "core/guided_step.h"
#include "guided_params.h"
#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "robot/panda_dynamics.h"
#include "robot/panda_kinematics.h"

static const double q0[7] = {0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785};

/* guided, at q0, at rest */
static void start(vi_guided_state *s, const vi_guided_params *p, vi_guided_step_input *in)
{
    assert_int_equal(vi_guided_init(s, p, q0), VI_OK);
    memset(in, 0, sizeof *in);
    memcpy(in->q_rad, q0, sizeof q0);
    in->follow = 1;
}

static void test_velocity_law_by_hand_and_iterations(void **state)
{
    (void)state;
    const vi_guided_params p = guided_test_params(VI_LAW_VELOCITY, VI_BASE_TRANSPARENT, q0);
    vi_guided_state s;
    vi_guided_step_input in;
    start(&s, &p, &in);
    vi_guided_step_output out;
    double J[42];
    vi_panda_jacobian(q0, VI_PANDA_TCP, J);
    unsigned seen[4] = {0};
    /* moving 1 s (joint 1 at 0.1 rad/s), still 1 s, moving 1 s: two iterations */
    for (int k = 0; k < 3000; ++k) {
        const int moving = k < 1000 || k >= 2000;
        in.dq_rad_s[0] = moving ? 0.1 : 0.0;
        assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
        if (k == 500) {
            for (int i = 0; i < 3; ++i) {
                const double v = J[7 * i] * 0.1;
                const double u = -fmin(500.0 * exp(-3.0 * fabs(v)), 50.0) * v; /* eq. 24 */
                assert_true(fabs(out.O_u_N[i] - u) < 1e-12);
            }
        }
        if (k == 999 || k == 1400 || k == 1999 || k == 2999) seen[(k + 1) / 1000 - (k == 1400)] = out.iteration;
    }
    assert_int_equal(seen[1], 1); /* first pass */
    assert_int_equal(seen[0], 1); /* still for 0.4 s: not over yet, same iteration */
    assert_int_equal(seen[2], 1); /* still for 1 s: over, the next has not begun */
    assert_int_equal(seen[3], 2); /* moving again: the second */
    vi_guided_free(&s);
}

/* A twitch shorter than iteration_min_s (the field pushing the arm before the human starts), then still: no
 * iteration, and the ILC's gains are back where they were; then a real movement is the first. */
static void test_a_twitch_is_no_iteration(void **state)
{
    (void)state;
    vi_guided_params p = guided_test_params(VI_LAW_ILC, VI_BASE_TRANSPARENT, q0);
    p.iteration_min_s = 0.2;
    p.ilc = (vi_ilc_params){{4, 4, 4}, {0.2, 0.2, 0.2}, {0.2, 0.2, 0.2}, {5, 5, 5}, 0.02, 0.02, 24.0, 1e-3, 0.0, 0.0,
                            701};
    vi_guided_state s;
    vi_guided_step_input in;
    start(&s, &p, &in);
    vi_guided_step_output out;
    vi_guided_gains before = s.ilc.profile[5];
    for (int k = 0; k < 1600; ++k) {
        in.dq_rad_s[0] = k < 50 ? 0.1 : (k >= 1000 ? 0.1 : 0.0); /* 50 ms twitch, still 0.95 s, then moving */
        in.O_f_h_N[0] = k < 50 ? 2.0 : 0.0;
        assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
        if (k == 49) assert_int_equal(out.iteration, 1); /* counted while it moves ... */
        if (k == 999) {
            assert_int_equal(out.iteration, 0); /* ... and undone when it proves a twitch */
            for (int i = 0; i < 9; ++i) assert_true(fabs(s.ilc.profile[5].K[i] - before.K[i]) < 1e-12);
            for (int i = 0; i < 3; ++i) assert_true(fabs(s.ilc.profile[5].k_p[i] - before.k_p[i]) < 1e-12);
        }
    }
    assert_int_equal(out.iteration, 1);
    vi_guided_free(&s);
}

static void test_bound_and_transparent_base(void **state)
{
    (void)state;
    vi_guided_params p = guided_test_params(VI_LAW_OFF, VI_BASE_TRANSPARENT, q0);
    vi_guided_state s;
    vi_guided_step_input in;
    start(&s, &p, &in);
    in.q_rad[0] += 0.05; /* the TCP off the reference, at rest: the transparent base pulls nothing back */
    vi_guided_step_output out;
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    for (int i = 0; i < 3; ++i) assert_true(fabs(out.impedance.O_F[i]) < 1e-12);
    p.base = VI_BASE_ADMITTANCE; /* the admittance base does */
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    assert_true(fabs(out.impedance.O_F[1]) > 10.0);
    in.O_f_h_N[2] = 100.0; /* beyond the 60 N bound: not followed, flagged, not latched */
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    assert_true(out.status & VI_STATUS_WRENCH_BOUND);
    assert_int_equal(out.faults, 0);
    assert_true(fabs(s.O_v_r_m_s[2]) < 1e-9); /* not followed (rounding of eq. 5 at rest only) */
    in.O_f_h_N[2] = 0.0;
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    assert_false(out.status & VI_STATUS_WRENCH_BOUND);
    vi_guided_free(&s);
}

static void test_arm_inertia_in_eq5_and_law_axes(void **state)
{
    (void)state;
    vi_guided_params p = guided_test_params(VI_LAW_VELOCITY, VI_BASE_TRANSPARENT, q0);
    p.inertia = VI_INERTIA_ARM;
    p.law_axis[2] = 0;
    vi_guided_state s;
    vi_guided_step_input in;
    start(&s, &p, &in);
    double Lambda[36];
    assert_int_equal(vi_panda_cartesian_inertia(q0, VI_PANDA_TCP, Lambda), VI_OK);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) assert_true(s.O_M_kg[3 * i + j] == Lambda[6 * i + j]);
    /* from rest, one step of f: x_r - x_0 = (M + B dt)^-1 dt^2 f, so (M + B dt)(x_r - x_0) / dt^2 = f */
    const double p0[3] = {s.O_p_r_m[0], s.O_p_r_m[1], s.O_p_r_m[2]};
    in.O_f_h_N[0] = 4.0;
    in.O_f_h_N[1] = -2.0;
    in.O_f_h_N[2] = 1.0;
    in.dq_rad_s[1] = 0.2; /* moving (joint 2: along x and z): the velocity law acts along x, y only */
    vi_guided_step_output out;
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    for (int i = 0; i < 3; ++i) {
        double f = 0.0;
        for (int j = 0; j < 3; ++j)
            f += (Lambda[6 * i + j] + (i == j ? 50 * 1e-3 : 0.0)) * (s.O_p_r_m[j] - p0[j]) / 1e-6;
        assert_true(fabs(f - in.O_f_h_N[i]) < 1e-6);
    }
    double J[42];
    vi_panda_jacobian(q0, VI_PANDA_TCP, J);
    for (int i = 0; i < 2; ++i) {
        const double v = J[7 * i + 1] * 0.2;
        assert_true(fabs(out.O_u_N[i] + fmin(500.0 * exp(-3.0 * fabs(v)), 50.0) * v) < 1e-12);
    }
    assert_true(fabs(J[7 * 0 + 1] * 0.2) > 1e-2 && fabs(out.O_u_N[0]) > 0.5);
    assert_true(fabs(J[7 * 2 + 1] * 0.2) > 1e-2 && out.O_u_N[2] == 0.0); /* z moves, the law does not act on it */
    vi_guided_free(&s);
    const double stretched[7] = {0}; /* singular: the arm's inertia cannot be had */
    assert_int_equal(vi_guided_init(&s, &p, stretched), VI_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_velocity_law_by_hand_and_iterations),
        cmocka_unit_test(test_a_twitch_is_no_iteration),
        cmocka_unit_test(test_bound_and_transparent_base),
        cmocka_unit_test(test_arm_inertia_in_eq5_and_law_axes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
