/* The controller's supervisor (firmware/core/supervisor.c): each latch at its threshold exactly, and not one
 * event before it. Times are sums of powers of two, so every comparison is exact in binary. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "core/supervisor.h"
#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "robot/panda_limits.h"

static const vi_supervisor_params P = {.stale_ms = 15.625,
                                       .deadline_us = 500.0,
                                       .max_invalid_states = 20,
                                       .max_deadline_misses = 20,
                                       .wrench_timeout_ms = 62.5,
                                       .lockstep = 0};

static vi_sup_state_event good(double t_s) { return (vi_sup_state_event){t_s, 1, -1, VI_LIMIT_NONE, 0}; }
static vi_sup_state_event corrupt(double t_s) { return (vi_sup_state_event){t_s, 0, -1, VI_LIMIT_NONE, 0}; }

static void test_params_are_checked(void **state)
{
    (void)state;
    assert_int_equal(vi_supervisor_check(&P), VI_OK);
    vi_supervisor_params p = P;
    p.max_invalid_states = 0;
    assert_int_equal(vi_supervisor_check(&p), VI_E_ARG);
    p = P;
    p.stale_ms = 0.0;
    assert_int_equal(vi_supervisor_check(&p), VI_E_ARG);
    p = P;
    p.wrench_timeout_ms = 1.0 / 0.0;
    assert_int_equal(vi_supervisor_check(&p), VI_E_ARG);
}

static void test_state_invalid_on_the_20th_refused_state_in_a_row_not_the_19th(void **state)
{
    (void)state;
    vi_supervisor_state s;
    vi_supervisor_init(&s);
    assert_int_equal(vi_supervisor_on_state(&s, &P, &(vi_sup_state_event){0.0, 1, -1, 0, 0}), VI_SUP_ANSWER);
    for (int i = 0; i < 19; ++i) { /* 19 in a row, then a good one resets the run */
        const vi_sup_state_event e = corrupt(0.0);
        assert_int_equal(vi_supervisor_on_state(&s, &P, &e), VI_SUP_SKIP);
    }
    assert_int_equal(s.faults, 0);
    vi_sup_state_event e = good(0.0);
    assert_int_equal(vi_supervisor_on_state(&s, &P, &e), VI_SUP_ANSWER);
    for (int i = 0; i < 19; ++i) {
        e = corrupt(0.0);
        vi_supervisor_on_state(&s, &P, &e);
    }
    assert_int_equal(s.faults, 0);
    e = corrupt(0.0);
    assert_int_equal(vi_supervisor_on_state(&s, &P, &e), VI_SUP_SKIP);
    assert_int_equal(s.faults, VI_FAULT_STATE_INVALID);
    e = good(0.0); /* latched: a good state is answered (the law ramps to safe), the bit stays */
    assert_int_equal(vi_supervisor_on_state(&s, &P, &e), VI_SUP_ANSWER);
    assert_int_equal(s.faults, VI_FAULT_STATE_INVALID);
}

static void test_stale_at_exactly_stale_ms(void **state)
{
    (void)state;
    vi_supervisor_state s;
    vi_supervisor_init(&s);
    vi_supervisor_tick(&s, &P, 100.0); /* before the first state nothing is stale */
    assert_int_equal(s.faults, 0);
    const vi_sup_state_event e = good(0.5);
    vi_supervisor_on_state(&s, &P, &e);
    vi_supervisor_tick(&s, &P, 0.5 + 0.015625 - 0.0009765625);
    assert_int_equal(s.faults, 0);
    vi_supervisor_tick(&s, &P, 0.5 + 0.015625);
    assert_int_equal(s.faults, VI_FAULT_STATE_STALE);
}

static void test_a_late_state_is_stale_itself_and_lockstep_never_is(void **state)
{
    (void)state;
    vi_supervisor_state s;
    vi_supervisor_init(&s);
    vi_sup_state_event e = good(0.5);
    vi_supervisor_on_state(&s, &P, &e);
    e = good(0.5 + 0.015625);
    assert_int_equal(vi_supervisor_on_state(&s, &P, &e), VI_SUP_ANSWER);
    assert_int_equal(s.faults, VI_FAULT_STATE_STALE);
    vi_supervisor_params lock = P;
    lock.lockstep = 1;
    vi_supervisor_init(&s);
    e = good(0.5);
    vi_supervisor_on_state(&s, &lock, &e);
    vi_supervisor_tick(&s, &lock, 1000.0);
    vi_supervisor_step_done(&s, &lock, 1e6);
    assert_int_equal(s.faults, 0);
    assert_int_equal(s.overruns, 0);
}

static void test_deadline_after_exactly_max_deadline_misses(void **state)
{
    (void)state;
    vi_supervisor_state s;
    vi_supervisor_init(&s);
    vi_supervisor_step_done(&s, &P, 500.0); /* at the deadline is in time */
    assert_int_equal(s.overruns, 0);
    for (int i = 0; i < 19; ++i) vi_supervisor_step_done(&s, &P, 500.5);
    vi_supervisor_step_done(&s, &P, 100.0); /* in time: the run starts again */
    for (int i = 0; i < 19; ++i) vi_supervisor_step_done(&s, &P, 1000.0);
    assert_int_equal(s.faults, 0);
    assert_int_equal(s.overruns, 38);
    vi_supervisor_step_done(&s, &P, 1000.0);
    assert_int_equal(s.faults, VI_FAULT_DEADLINE);
    assert_int_equal(s.overruns, 39);
}

static void test_plant_braked_on_the_first_braked_state(void **state)
{
    (void)state;
    vi_supervisor_state s;
    vi_supervisor_init(&s);
    vi_sup_state_event e = good(0.0);
    vi_supervisor_on_state(&s, &P, &e);
    assert_int_equal(s.faults, 0);
    e.plant_braked = 1;
    assert_int_equal(vi_supervisor_on_state(&s, &P, &e), VI_SUP_ANSWER);
    assert_int_equal(s.faults, VI_FAULT_PLANT_BRAKED);
    e.plant_braked = 0; /* a released brake does not clear it */
    vi_supervisor_on_state(&s, &P, &e);
    assert_int_equal(s.faults, VI_FAULT_PLANT_BRAKED);
}

static void test_an_implausible_state_latches_at_once_with_its_joint_and_limit(void **state)
{
    (void)state;
    vi_supervisor_state s;
    vi_supervisor_init(&s);
    vi_sup_state_event e = good(0.0);
    vi_supervisor_on_state(&s, &P, &e);
    e.bad_joint = 5; /* joint 6 (0-based 5) too fast */
    e.limit = VI_LIMIT_SPEED;
    assert_int_equal(vi_supervisor_on_state(&s, &P, &e), VI_SUP_SAFE);
    assert_int_equal(s.faults, VI_FAULT_STATE_IMPLAUSIBLE);
    assert_int_equal(s.bad_joint, 6);
    assert_int_equal(s.bad_limit, VI_LIMIT_SPEED);
    e.bad_joint = 1; /* the first one is the one reported; all are counted */
    e.limit = VI_LIMIT_POSITION_LOW;
    assert_int_equal(vi_supervisor_on_state(&s, &P, &e), VI_SUP_SAFE);
    assert_int_equal(s.bad_joint, 6);
    assert_int_equal(s.implausible, 2);
    assert_int_equal(s.invalid_run, 0); /* a well-formed frame: not a refused one */
}

static void test_wrench_dead_man_at_wrench_timeout(void **state)
{
    (void)state;
    vi_supervisor_state s;
    vi_supervisor_init(&s);
    assert_false(vi_supervisor_wrench_fresh(&s, &P, 0.0));
    vi_supervisor_on_wrench(&s, 1.0);
    assert_true(vi_supervisor_wrench_fresh(&s, &P, 1.0));
    assert_true(vi_supervisor_wrench_fresh(&s, &P, 1.0625)); /* 62.5 ms later: still holds */
    assert_false(vi_supervisor_wrench_fresh(&s, &P, 1.0625 + 0.0009765625));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params_are_checked),
        cmocka_unit_test(test_state_invalid_on_the_20th_refused_state_in_a_row_not_the_19th),
        cmocka_unit_test(test_stale_at_exactly_stale_ms),
        cmocka_unit_test(test_a_late_state_is_stale_itself_and_lockstep_never_is),
        cmocka_unit_test(test_deadline_after_exactly_max_deadline_misses),
        cmocka_unit_test(test_plant_braked_on_the_first_braked_state),
        cmocka_unit_test(test_an_implausible_state_latches_at_once_with_its_joint_and_limit),
        cmocka_unit_test(test_wrench_dead_man_at_wrench_timeout),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
