/* The simulated plant's guard (sim_plant/bus/plant_guard.c): the torque-limit and rate reflex, the watchdog
 * in simulated steps, the E-stop brake and what its release clears, each at its threshold exactly. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "plant_guard.h"

/* the Panda's torque limits, its 1000 Nm/s rate limit, 1 kHz, a 3 ms watchdog */
static const vi_plant_guard_params P = {7, {87, 87, 87, 87, 12, 12, 12}, 1000.0, 1e-3, 3};
static const double ZERO[7] = {0};

static void started(vi_plant_guard_state *s)
{
    vi_plant_guard_init(s);
    assert_int_equal(vi_plant_guard_command(s, &P, 0, ZERO, 1), 1);
    vi_plant_guard_tick(s, &P, 0);
}

static void test_held_without_fault_until_the_first_command(void **state)
{
    (void)state;
    vi_plant_guard_state s;
    vi_plant_guard_init(&s);
    for (long k = 0; k < 1000; ++k) vi_plant_guard_tick(&s, &P, k); /* no watchdog before the first command */
    assert_true(vi_plant_guard_held(&s));
    assert_int_equal(s.faults, 0);
    assert_int_equal(s.brake_step, -1);
    double tau[7] = {1, 1, 1, 1, 1, 1, 1};
    assert_int_equal(vi_plant_guard_command(&s, &P, 1000, tau, 1), 1);
    assert_false(vi_plant_guard_held(&s));
    double out[7];
    vi_plant_guard_torque(&s, &P, out);
    assert_true(out[0] == 1.0 && out[6] == 1.0);
    assert_int_equal(vi_plant_guard_command(&s, &P, 1001, tau, 0), 1); /* CmdMode 0: zero torque */
    vi_plant_guard_torque(&s, &P, out);
    assert_true(out[0] == 0.0);
}

static void test_watchdog_brakes_after_exactly_watchdog_steps_in_simulated_time(void **state)
{
    (void)state;
    vi_plant_guard_state s;
    started(&s); /* last command at step 0 */
    vi_plant_guard_tick(&s, &P, 1);
    vi_plant_guard_tick(&s, &P, 2);
    assert_false(s.braking);
    vi_plant_guard_tick(&s, &P, 3); /* 3 steps without a command: 3 ms */
    assert_true(s.braking);
    assert_int_equal(s.faults, VI_PLANT_FAULT_WATCHDOG);
    assert_int_equal(s.brake_step, 3);
    double out[7] = {1};
    vi_plant_guard_torque(&s, &P, out);
    assert_true(out[0] == 0.0);
}

static void test_limit_and_rate_violations_are_refused_and_latch(void **state)
{
    (void)state;
    vi_plant_guard_state s;
    started(&s);
    double tau[7] = {0};
    tau[4] = 12.0 + 1e-9; /* joint 5 beyond 12 Nm */
    assert_int_equal(vi_plant_guard_command(&s, &P, 1, tau, 1), 0);
    assert_int_equal(s.faults, VI_PLANT_FAULT_TORQUE_LIMIT);
    assert_true(s.tau_cmd_Nm[4] == 0.0); /* never applied */
    started(&s);
    tau[4] = 1.0 + 2e-4; /* 1 Nm per 1 ms step (+ two DBC quanta) is the rate limit: at it is accepted */
    assert_int_equal(vi_plant_guard_command(&s, &P, 1, tau, 1), 1);
    tau[4] = 2.0 + 4e-4 + 1e-6; /* beyond it */
    assert_int_equal(vi_plant_guard_command(&s, &P, 2, tau, 1), 0);
    assert_int_equal(s.faults, VI_PLANT_FAULT_TORQUE_RATE);
    assert_int_equal(s.refused, 1);
    tau[4] = 3.0; /* 2 Nm over the 2 steps since the last accepted one (a lost command) is within the rate */
    assert_int_equal(vi_plant_guard_command(&s, &P, 3, tau, 1), 1);
}

static void test_estop_brakes_at_once_and_release_clears_every_latched_bit(void **state)
{
    (void)state;
    vi_plant_guard_state s;
    started(&s);
    double tau[7] = {0};
    tau[0] = 100.0;
    vi_plant_guard_command(&s, &P, 1, tau, 1); /* TORQUE_LIMIT latched */
    vi_plant_guard_estop(&s, 2, 1);
    assert_true(s.braking);
    assert_int_equal(s.faults, VI_PLANT_FAULT_TORQUE_LIMIT | VI_PLANT_FAULT_ESTOP);
    assert_int_equal(s.brake_step, 2);
    for (long k = 3; k < 50; ++k) vi_plant_guard_tick(&s, &P, k); /* braked: the watchdog adds nothing */
    assert_int_equal(s.faults, VI_PLANT_FAULT_TORQUE_LIMIT | VI_PLANT_FAULT_ESTOP);
    vi_plant_guard_estop(&s, 50, 0); /* the explicit reset */
    assert_false(s.braking);
    assert_int_equal(s.faults, 0);
    assert_int_equal(s.resets, 1);
    assert_int_equal(s.brake_step, 2); /* the first braked step stays on record */
    vi_plant_guard_tick(&s, &P, 52);   /* the watchdog restarts at the release */
    assert_false(s.braking);
    vi_plant_guard_tick(&s, &P, 53);
    assert_true(s.braking);
    assert_int_equal(s.faults, VI_PLANT_FAULT_WATCHDOG);
}

static void test_release_while_not_braked_changes_nothing(void **state)
{
    (void)state;
    vi_plant_guard_state s;
    started(&s);
    double tau[7] = {0};
    tau[0] = 100.0;
    vi_plant_guard_command(&s, &P, 1, tau, 1);
    vi_plant_guard_estop(&s, 1, 0);
    assert_int_equal(s.faults, VI_PLANT_FAULT_TORQUE_LIMIT);
    assert_int_equal(s.resets, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_held_without_fault_until_the_first_command),
        cmocka_unit_test(test_watchdog_brakes_after_exactly_watchdog_steps_in_simulated_time),
        cmocka_unit_test(test_limit_and_rate_violations_are_refused_and_latch),
        cmocka_unit_test(test_estop_brakes_at_once_and_release_clears_every_latched_bit),
        cmocka_unit_test(test_release_while_not_braked_changes_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
