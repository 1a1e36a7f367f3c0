/* The door task (firmware/core/door_task.h): phases, the circular plan by hand, the 5 cm rule that holds
 * the planner, and the GMR freeze while the hand stands still. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "core/door_task.h"
#include "common/vi_error.h"

static const vi_door_task_params P = {{0.5, 0.3}, 0.4, 0.3,  1.0,  2.0, 0.05, 0.005, 0.01, 0.1,
                                      0.2,        0.2, 0.05, 1e-3, 0,   0.0,  0.0,   0.0};
static const double R0[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};

static void test_plan_by_hand(void **state)
{
    (void)state;
    double h[3];
    vi_door_handle(&P, 0.0, h);
    assert_true(fabs(h[0] - 0.5) < 1e-15 && fabs(h[1] - 0.0) < 1e-15 && h[2] == 0.4); /* closed: hinge + (0, -R) */
    vi_door_handle(&P, 1.5707963267948966, h);
    assert_true(fabs(h[0] - 0.2) < 1e-15 && fabs(h[1] - 0.3) < 1e-15); /* a quarter turn: towards -x */
}

/* runs the task with the hand exactly on the plan (or held at hold_at if not NULL) */
static void run(vi_door_task_state *s, int steps, const double *hold_at, vi_door_task_output *out, int *paused,
                int *frozen)
{
    double p[3], v[3] = {0, 0, 0};
    for (int k = 0; k < steps; ++k) {
        if (hold_at)
            memcpy(p, hold_at, sizeof p);
        else
            memcpy(p, out->O_p_d_m, sizeof p);
        if (!hold_at) memcpy(v, out->O_v_d, sizeof v);
        vi_door_task_step(s, &P, p, v, out);
        *paused += out->planner_paused;
        *frozen += out->gmr_frozen;
    }
}

/* the task at the closed handle h, its output primed with the handle as target */
static void start(vi_door_task_state *s, vi_door_task_output *out, double h[3])
{
    vi_door_handle(&P, 0.0, h);
    assert_int_equal(vi_door_task_init(s, &P, h, R0), VI_OK);
    memset(out, 0, sizeof *out);
    memcpy(out->O_p_d_m, h, 3 * sizeof *h);
}

static void test_phases_and_the_plan(void **state)
{
    (void)state;
    vi_door_task_state s;
    vi_door_task_output out;
    double h[3];
    start(&s, &out, h);
    int paused = 0, frozen = 0;
    run(&s, 150, NULL, &out, &paused, &frozen); /* at the handle and still: approach ends after 0.1 s */
    assert_int_equal(s.phase, VI_DOOR_GRASP);
    run(&s, 250, NULL, &out, &paused, &frozen);
    assert_int_equal(s.phase, VI_DOOR_OPEN);
    run(&s, 1000, NULL, &out, &paused, &frozen); /* the quintic 10 u^3 - 15 u^4 + 6 u^5 of the plan clock */
    const double u = s.tau_s / P.open_s;
    assert_true(u > 0.3 && u < 0.7);
    assert_true(fabs(s.theta_d_rad - P.target_rad * u * u * u * (10 - 15 * u + 6 * u * u)) < 1e-12);
    double want[3];
    vi_door_handle(&P, s.theta_d_rad, want);
    for (int i = 0; i < 3; ++i) assert_true(fabs(out.O_p_d_m[i] - want[i]) < 1e-12);
    /* the hand turns with the door: R_d = Rz(-theta) R0 */
    assert_true(fabs(out.O_R_d[0] - cos(s.theta_d_rad)) < 1e-12 && fabs(out.O_R_d[3] + sin(s.theta_d_rad)) < 1e-12);
    /* the planned velocity is the derivative of the plan */
    const double th0 = s.theta_d_rad;
    double p0[3];
    memcpy(p0, out.O_p_d_m, sizeof p0);
    run(&s, 1, NULL, &out, &paused, &frozen);
    for (int i = 0; i < 2; ++i) assert_true(fabs((out.O_p_d_m[i] - p0[i]) / 1e-3 - out.O_v_d[i]) < 1e-3);
    assert_true(fabs(-(s.theta_d_rad - th0) / 1e-3 - out.O_v_d[5]) < 1e-9);
    run(&s, 1400, NULL, &out, &paused, &frozen); /* the rest of the plan, settle, release */
    assert_true(fabs(s.theta_d_rad - 1.0) < 1e-12);
    assert_true(s.phase >= VI_DOOR_RELEASE);
    run(&s, 300, NULL, &out, &paused, &frozen);
    assert_int_equal(s.phase, VI_DOOR_DONE);
    assert_int_equal(paused, 0);
}

/* The desired twist's rate (eq. 24's a_d) is the derivative of the desired twist along the opening: central
 * differences of v_d and w_d over the planner's own steps, with the hand on the plan. v_d is the step's backward
 * difference of theta_d (the rate half a step back) and a_d the quintic's exact second derivative, so they differ
 * by dt / 2 times the third derivative (7.5 rad/s^3 at most for this 2 s plan of 1 rad) times (R + 1): 0.005. */
static void test_desired_acceleration_is_the_twists_rate(void **state)
{
    (void)state;
    vi_door_task_state s;
    vi_door_task_output out, prev, next;
    double h[3];
    start(&s, &out, h);
    int paused = 0, frozen = 0;
    run(&s, 400, NULL, &out, &paused, &frozen); /* through the approach and the grasp into the opening */
    assert_int_equal(s.phase, VI_DOOR_OPEN);
    double worst = 0.0, biggest = 0.0;
    prev = out;
    run(&s, 1, NULL, &out, &paused, &frozen);
    for (int k = 0; k < 1900; ++k) {
        const vi_door_task_output mid = out;
        next = out;
        run(&s, 1, NULL, &next, &paused, &frozen);
        for (int i = 0; i < 6; ++i) {
            const double fd = (next.O_v_d[i] - prev.O_v_d[i]) / (2 * P.dt_s);
            worst = fmax(worst, fabs(mid.O_a_d[i] - fd));
            biggest = fmax(biggest, fabs(mid.O_a_d[i]));
        }
        prev = mid;
        out = next;
    }
    printf("a_d: largest %.4g, worst difference from the twist's rate %.3g\n", biggest, worst);
    assert_true(biggest > 0.1 && worst < 0.005);
    assert_int_equal(paused, 0);
}

static void test_planner_waits_beyond_5cm_and_the_gmr_freezes(void **state)
{
    (void)state;
    vi_door_task_state s;
    vi_door_task_output out;
    double h[3];
    start(&s, &out, h);
    int paused = 0, frozen = 0;
    run(&s, 400, NULL, &out, &paused, &frozen);
    assert_int_equal(s.phase, VI_DOOR_OPEN);
    /* the door is held at the closed handle: the plan runs away until the error passes 5 cm, then waits */
    paused = frozen = 0;
    run(&s, 1500, h, &out, &paused, &frozen);
    double pd[3];
    vi_door_handle(&P, s.theta_d_rad, pd);
    const double err = hypot(pd[0] - h[0], pd[1] - h[1]);
    assert_true(err > 0.05 && err < 0.0501); /* stopped right past 5 cm */
    assert_true(paused > 700);               /* from about 0.17 rad (5 cm / 0.3 m) on */
    assert_int_equal(frozen, 1500);          /* the hand stood still all along */
    const double held = s.theta_d_rad;
    run(&s, 500, h, &out, &paused, &frozen);
    assert_true(s.theta_d_rad == held); /* no creeping */
}

static void test_bad_parameters(void **state)
{
    (void)state;
    vi_door_task_state s;
    vi_door_task_params bad = P;
    bad.radius_m = 0.0;
    const double p[3] = {0.5, 0, 0.4};
    assert_int_equal(vi_door_task_init(&s, &bad, p, R0), VI_E_ARG);
    bad = P;
    bad.open_s = NAN;
    assert_int_equal(vi_door_task_init(&s, &bad, p, R0), VI_E_ARG);
}

/* the Kasa fit by hand: points of a known circle give it back exactly; points on a line give no circle */
static void test_circle_fit(void **state)
{
    (void)state;
    double S[9] = {0}, L[9] = {0};
    for (int k = 0; k < 40; ++k) {
        const double t = 0.02 * k, x = 0.03 + 0.33 * cos(t) - (0.03 + 0.33), y = 0.33 + 0.33 * sin(t) - 0.33;
        const double z = x * x + y * y, add[9] = {x * x, x * y, y * y, x, y, 1.0, x * z, y * z, z};
        for (int i = 0; i < 9; ++i) S[i] += add[i];
        const double lx = 0.01 * k, ly = 0.5 * lx, lz = lx * lx + ly * ly,
                     line[9] = {lx * lx, lx * ly, ly * ly, lx, ly, 1.0, lx * lz, ly * lz, lz};
        for (int i = 0; i < 9; ++i) L[i] += line[i];
    }
    double c[2], r;
    assert_int_equal(vi_circle_fit(S, c, &r), 1);
    assert_true(fabs(c[0] - (-0.33)) < 1e-9 && fabs(c[1] - 0.0) < 1e-9 && fabs(r - 0.33) < 1e-9);
    assert_int_equal(vi_circle_fit(L, c, &r), 0);
}

/* The real hinge 3 cm off the nominal one along x and y: the hand, held on the real door's arc by the
 * compliance along the panel, goes where the plan points on that arc, or lags it by 0.1 rad (a closing spring
 * against the hand's stiffness). With the estimate the planner's hinge ends within 2 mm of the real one and
 * the real door at the target within 1 deg, lag or not; with the nominal circle it ends more than 5 deg short. */
static void test_hinge_estimate_opens_an_offset_door_to_its_target(void **state)
{
    (void)state;
    for (int run = 0; run < 3; ++run) {
        const int estimate = run > 0;
        const double lag = run == 2 ? 0.1 : 0.0;
        vi_door_task_params p = P;
        p.estimate_hinge = estimate;
        p.estimate_arc_m = 0.03;
        p.estimate_tau_s = 0.3;
        p.max_hinge_shift_m = 0.1;
        vi_door_task_state s;
        vi_door_task_output out;
        double h[3];
        vi_door_handle(&p, 0.0, h);
        assert_int_equal(vi_door_task_init(&s, &p, h, R0), VI_OK);
        const double c[2] = {p.hinge_m[0] + 0.03, p.hinge_m[1] + 0.03};
        const double R = hypot(h[0] - c[0], h[1] - c[1]), phi0 = atan2(h[1] - c[1], h[0] - c[0]);
        double hand[3] = {h[0], h[1], h[2]}, v[3] = {0, 0, 0}, opened = 0.0;
        for (int k = 0; k < 9000; ++k) {
            vi_door_task_step(&s, &p, hand, v, &out);
            if (s.phase == VI_DOOR_OPEN)
                opened = phi0 - atan2(hand[1] - c[1], hand[0] - c[0]); /* as the hand lets go */
            /* the hand on the real arc where the plan points, turned back by the lag (not behind the grasp) */
            const double phi_d = atan2(out.O_p_d_m[1] - c[1], out.O_p_d_m[0] - c[0]);
            const double phi = fmin(phi0, phi_d + (s.phase == VI_DOOR_OPEN ? lag : 0.0));
            const double nx = c[0] + R * cos(phi), ny = c[1] + R * sin(phi);
            v[0] = (nx - hand[0]) / 1e-3;
            v[1] = (ny - hand[1]) / 1e-3;
            hand[0] = nx;
            hand[1] = ny;
        }
        assert_int_equal(s.phase, VI_DOOR_DONE);
        printf("hinge %s, lag %.1f rad: real door opened %.2f deg of %.2f; planner's hinge %.1f / %.1f mm off the real "
               "one\n",
               estimate ? "estimate" : "nominal", lag, opened * 57.29577951308232, p.target_rad * 57.29577951308232,
               1e3 * (s.O_hinge_m[0] - c[0]), 1e3 * (s.O_hinge_m[1] - c[1]));
        if (estimate) {
            assert_true(s.fit_used);
            assert_true(hypot(s.O_hinge_m[0] - c[0], s.O_hinge_m[1] - c[1]) < 2e-3);
            assert_true(fabs(opened - p.target_rad) < 1.0 / 57.29577951308232);
        } else {
            assert_true(fabs(opened - p.target_rad) > 5.0 / 57.29577951308232);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plan_by_hand),
        cmocka_unit_test(test_circle_fit),
        cmocka_unit_test(test_hinge_estimate_opens_an_offset_door_to_its_target),
        cmocka_unit_test(test_phases_and_the_plan),
        cmocka_unit_test(test_desired_acceleration_is_the_twists_rate),
        cmocka_unit_test(test_planner_waits_beyond_5cm_and_the_gmr_freezes),
        cmocka_unit_test(test_bad_parameters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
