/* The door task (firmware/app/door_task.h): phases, the circular plan by hand, the 5 cm rule that holds
 * the planner, and the GMR freeze while the hand stands still. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "app/door_task.h"
#include "common/vi_error.h"

static const vi_door_task_params P = {{0.5, 0.3}, 0.4, 0.3, 1.0, 2.0, 0.05, 0.005, 0.01, 0.1, 0.2, 0.2, 0.05, 1e-3};
static const double R0[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};

static void test_plan_by_hand(void **state)
{
    (void)state;
    double h[3];
    vi_door_handle(&P, 0.0, h);
    assert_true(fabs(h[0] - 0.5) < 1e-15 && fabs(h[1] - 0.0) < 1e-15 && h[2] == 0.4); /* closed: hinge + (0, -R) */
    vi_door_handle(&P, 1.5707963267948966, h);
    assert_true(fabs(h[0] - 0.2) < 1e-15 && fabs(h[1] - 0.3) < 1e-15);                /* a quarter turn: towards -x */
}

/* runs the task with the hand exactly on the plan (or held at hold_at if not NULL) */
static void run(vi_door_task_state *s, int steps, const double *hold_at, vi_door_task_output *out, int *paused, int *frozen)
{
    double p[3], v[3] = {0, 0, 0};
    for (int k = 0; k < steps; ++k) {
        if (hold_at) memcpy(p, hold_at, sizeof p);
        else memcpy(p, out->O_p_d_m, sizeof p);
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
    run(&s, 150, NULL, &out, &paused, &frozen);                /* at the handle and still: approach ends after 0.1 s */
    assert_int_equal(s.phase, VI_DOOR_GRASP);
    run(&s, 250, NULL, &out, &paused, &frozen);
    assert_int_equal(s.phase, VI_DOOR_OPEN);
    run(&s, 1000, NULL, &out, &paused, &frozen);               /* the quintic 10 u^3 - 15 u^4 + 6 u^5 of the plan clock */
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
    run(&s, 1400, NULL, &out, &paused, &frozen);               /* the rest of the plan, settle, release */
    assert_true(fabs(s.theta_d_rad - 1.0) < 1e-12);
    assert_true(s.phase >= VI_DOOR_RELEASE);
    run(&s, 300, NULL, &out, &paused, &frozen);
    assert_int_equal(s.phase, VI_DOOR_DONE);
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
    assert_true(err > 0.05 && err < 0.0501);                   /* stopped right past 5 cm */
    assert_true(paused > 700);                                 /* from about 0.17 rad (5 cm / 0.3 m) on */
    assert_int_equal(frozen, 1500);                            /* the hand stood still all along */
    const double held = s.theta_d_rad;
    run(&s, 500, h, &out, &paused, &frozen);
    assert_true(s.theta_d_rad == held);                        /* no creeping */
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plan_by_hand),
        cmocka_unit_test(test_phases_and_the_plan),
        cmocka_unit_test(test_planner_waits_beyond_5cm_and_the_gmr_freezes),
        cmocka_unit_test(test_bad_parameters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
