/* The plant's node (sim_plant/bus/plant_node.c) driven through scripted event sequences: every rule of the
 * plant's half of the lock-step protocol with exact counts (the lock-step cases of tests/bus/test_faults.py as
 * unit tests). Times and the step are powers of two, so every comparison is exact in binary. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "plant_node.h"

#define DT (1.0 / 1024.0)

static const double ZERO[7] = {0};
static const double TOO_MUCH[7] = {0, 0, 0, 0, 13.0, 0, 0}; /* joint 5 beyond its 12 Nm */

/* the Panda's limits, 1000 Nm/s, a 3-step watchdog; lock-step waits of 1/2 s, a start of 1/16 s repeated every 1/128 s
 */
static vi_plant_node_params params(int lockstep)
{
    vi_plant_node_params p = {{7, {87, 87, 87, 87, 12, 12, 12}, 1000.0, DT, 3}, lockstep, 0.5, 0.0625, 0.0078125, 0.0};
    return p;
}

static void started(vi_plant_node *n)
{
    const vi_plant_node_params p = params(1);
    assert_int_equal(vi_plant_node_init(n, &p), 0);
    vi_plant_node_start(n, 0.0);
    assert_int_equal(vi_plant_node_begin(n, 0, 0.0), VI_PLANT_WAIT_START);
    assert_int_equal(vi_plant_node_on_command(n, 0.0, ZERO, 1), VI_PLANT_COMMAND_ACCEPTED);
    assert_int_equal(vi_plant_node_end(n, NAN), 1);
}

static void test_the_first_state_is_repeated_until_the_start_wait_ends(void **unused)
{
    (void)unused;
    vi_plant_node n;
    const vi_plant_node_params p = params(1);
    assert_int_equal(vi_plant_node_init(&n, &p), 0);
    assert_int_equal(vi_plant_node_begin(&n, 0, 1.0), VI_PLANT_WAIT_START);
    assert_int_equal(vi_plant_node_slice_us(&n, 1.0), 7812); /* to the first repeat, not the whole start */
    int repeats = 0;
    double t = 1.0;
    while (!n.over) { /* silence every 1/256 s */
        t += 1.0 / 256.0;
        repeats += (vi_plant_node_on_silence(&n, t) & VI_PLANT_REPEAT_STATE) != 0;
    }
    assert_true(t == 1.0625);
    assert_int_equal(repeats, 8);                    /* at 1 + i/128, i = 1..8 */
    assert_int_equal(vi_plant_node_end(&n, NAN), 0); /* no controller answered */
}

static void test_a_refused_first_command_ends_the_start_without_a_controller(void **unused)
{
    (void)unused;
    vi_plant_node n;
    const vi_plant_node_params p = params(1);
    assert_int_equal(vi_plant_node_init(&n, &p), 0);
    vi_plant_node_begin(&n, 0, 0.0);
    assert_int_equal(vi_plant_node_on_command(&n, 0.0, TOO_MUCH, 1), VI_PLANT_COMMAND_REFUSED);
    assert_true(n.over);
    assert_int_equal(vi_plant_node_end(&n, NAN), 0);
    assert_int_equal(n.guard.faults, VI_PLANT_FAULT_TORQUE_LIMIT);
}

static void test_lockstep_waits_for_the_command_of_its_own_state(void **unused)
{
    (void)unused;
    vi_plant_node n;
    started(&n);
    for (long k = 1; k <= 100; ++k) {
        assert_int_equal(vi_plant_node_next_kind(&n), VI_PLANT_WAIT_COMMAND);
        assert_int_equal(vi_plant_node_begin(&n, k, NAN), VI_PLANT_WAIT_COMMAND);
        assert_int_equal(vi_plant_node_slice_us(&n, NAN), 500000); /* the link keeps this budget */
        /* the answer to the state before, repeated or late: stale, the wait goes on */
        assert_int_equal(vi_plant_node_on_command(&n, (double)(k - 1), ZERO, 1), VI_PLANT_COMMAND_STALE);
        assert_int_equal(vi_plant_node_on_command(&n, (double)(k + 1), ZERO, 1), VI_PLANT_COMMAND_STALE);
        assert_false(n.over);
        assert_int_equal(vi_plant_node_on_command(&n, (double)k, ZERO, 1), VI_PLANT_COMMAND_ACCEPTED);
        assert_true(n.over);
        assert_int_equal(vi_plant_node_end(&n, NAN), 1);
    }
    assert_int_equal(n.guard.commands, 101);
    assert_int_equal(n.guard.faults, 0);
}

static void test_refused_or_missing_commands_are_counted_by_the_watchdog(void **unused)
{
    (void)unused;
    vi_plant_node n;
    started(&n);
    /* step 1: refused (the wait ends at once); steps 2, 3: the budget runs out; step 3 brakes (3 steps without one) */
    vi_plant_node_begin(&n, 1, NAN);
    assert_int_equal(vi_plant_node_on_command(&n, 1.0, TOO_MUCH, 1), VI_PLANT_COMMAND_REFUSED);
    assert_true(n.over);
    vi_plant_node_end(&n, NAN);
    for (long k = 2; k <= 3; ++k) {
        assert_int_equal(vi_plant_node_begin(&n, k, NAN), VI_PLANT_WAIT_COMMAND);
        assert_int_equal(vi_plant_node_on_silence(&n, NAN), VI_PLANT_WAIT_OVER);
        vi_plant_node_end(&n, NAN);
        assert_int_equal(n.guard.braking, k == 3);
    }
    assert_int_equal(n.guard.brake_step, 3);
    assert_int_equal(n.guard.faults, VI_PLANT_FAULT_TORQUE_LIMIT | VI_PLANT_FAULT_WATCHDOG);
    assert_int_equal(vi_plant_node_mode_bits(&n, 1), VI_JOINT_STATE_PLANT_MODE_BRAKED_GRAVITY_COMPENSATED_LOCKSTEP);
}

static void test_a_braked_plant_waits_one_step_then_a_release_resumes_the_handshake(void **unused)
{
    (void)unused;
    vi_plant_node n;
    started(&n);
    vi_plant_node_begin(&n, 1, NAN);
    vi_plant_node_on_estop(&n, 1);
    assert_false(n.over); /* an E-stop is no answer */
    vi_plant_node_on_silence(&n, NAN);
    vi_plant_node_end(&n, NAN);
    assert_int_equal(n.guard.faults, VI_PLANT_FAULT_ESTOP);
    int waits = 0;
    for (long k = 2; k < 6; ++k, ++waits) { /* braked and unanswered: one dt of wall time per step */
        assert_int_equal(vi_plant_node_begin(&n, k, 2.0), VI_PLANT_WAIT_BRAKED);
        assert_int_equal(vi_plant_node_slice_us(&n, 2.0), 976);
        assert_int_equal(vi_plant_node_on_silence(&n, 2.0 + DT / 2), VI_PLANT_GO_ON);
        assert_int_equal(vi_plant_node_on_silence(&n, 2.0 + DT), VI_PLANT_WAIT_OVER);
        assert_int_equal(vi_plant_node_end(&n, NAN), 1);
    }
    assert_int_equal(waits, 4);
    /* braked, the command for k still ends the wait (checked, not applied); the release clears every bit */
    vi_plant_node_begin(&n, 6, 3.0);
    assert_int_equal(vi_plant_node_on_command(&n, 6.0, ZERO, 1), VI_PLANT_COMMAND_ACCEPTED);
    assert_true(n.over);
    vi_plant_node_on_estop(&n, 0);
    vi_plant_node_end(&n, NAN);
    assert_int_equal(n.guard.faults, 0);
    assert_int_equal(n.guard.resets, 1);
    assert_int_equal(vi_plant_node_next_kind(&n), VI_PLANT_WAIT_COMMAND);
}

static void test_real_time_ticks_on_an_absolute_clock_and_applies_the_latest_command(void **unused)
{
    (void)unused;
    vi_plant_node n;
    const vi_plant_node_params p = params(0);
    assert_int_equal(vi_plant_node_init(&n, &p), 0);
    vi_plant_node_start(&n, 1.0);
    assert_int_equal(vi_plant_node_begin(&n, 0, 1.0), VI_PLANT_WAIT_TICK);
    assert_int_equal(vi_plant_node_on_command(&n, 99.0, ZERO, 1), VI_PLANT_COMMAND_ACCEPTED); /* StateStep unread */
    double tau[7] = {0, 0, 0, 0, 0.5, 0, 0};
    assert_int_equal(vi_plant_node_on_command(&n, 99.0, tau, 1), VI_PLANT_COMMAND_ACCEPTED);
    assert_false(n.over); /* commands never end a tick */
    assert_int_equal(vi_plant_node_on_silence(&n, 1.0 + DT / 2), VI_PLANT_GO_ON);
    assert_int_equal(vi_plant_node_on_silence(&n, 1.0 + DT), VI_PLANT_WAIT_OVER);
    vi_plant_node_end(&n, NAN);
    double out[7];
    vi_plant_guard_torque(&n.guard, &n.p.guard, out);
    assert_true(out[4] == 0.5);
    /* a late step keeps the clock: the next tick is t0 + 2 dt, however late its wait begins */
    vi_plant_node_begin(&n, 1, 1.0 + 1.5 * DT);
    assert_true(n.until_s == 1.0 + 2 * DT);
    assert_int_equal(vi_plant_node_slice_us(&n, 1.0 + 3 * DT), 0);
    /* no command for 3 ticks: the watchdog brakes at step 3 */
    for (long k = 1; k <= 3; ++k) {
        if (k > 1) vi_plant_node_begin(&n, k, 1.0 + (double)k * DT);
        vi_plant_node_on_silence(&n, 1.0 + (double)(k + 1) * DT);
        vi_plant_node_end(&n, NAN);
    }
    assert_int_equal(n.guard.brake_step, 3);
    assert_int_equal(vi_plant_node_mode_bits(&n, 0), VI_JOINT_STATE_PLANT_MODE_BRAKED);
}

static void test_a_paced_lockstep_keeps_to_the_wall_clock_from_the_first_answer(void **unused)
{
    (void)unused;
    vi_plant_node n;
    vi_plant_node_params p = params(1);
    p.pace = 0.5; /* half real time: a step every 2 dt of wall time */
    assert_int_equal(vi_plant_node_init(&n, &p), 0);
    assert_true(isinf(vi_plant_node_not_before_s(&n, 0))); /* step 0 waits for the controller */
    vi_plant_node_begin(&n, 0, 3.0);
    vi_plant_node_on_command(&n, 0.0, ZERO, 1);
    vi_plant_node_end(&n, 5.0); /* answered at 5 s: the pace's clock starts there */
    assert_true(vi_plant_node_not_before_s(&n, 1) == 5.0);
    assert_true(vi_plant_node_not_before_s(&n, 1001) == 5.0 + 1000.0 * 2 * DT);
    /* unpaced (or real time): never held back */
    p.pace = 0.0;
    assert_int_equal(vi_plant_node_init(&n, &p), 0);
    assert_true(isinf(vi_plant_node_not_before_s(&n, 1000)) && vi_plant_node_not_before_s(&n, 1000) < 0);
    p = params(0);
    p.pace = 1.0;
    assert_int_equal(vi_plant_node_init(&n, &p), 0);
    assert_true(isinf(vi_plant_node_not_before_s(&n, 1000)));
    p.pace = -1.0;
    assert_int_not_equal(vi_plant_node_init(&n, &p), 0);
}

static void test_plant_status_every_tenth_step_with_the_command_age(void **unused)
{
    (void)unused;
    vi_plant_node n;
    started(&n);
    int due = 0;
    for (long k = 0; k < 100; ++k) due += vi_plant_node_status_due(k);
    assert_int_equal(due, 10);
    vi_plant_status_msg ps;
    vi_plant_node_status(&n, 8, &ps); /* last command at step 0 */
    assert_true(ps.Step == 8.0 && ps.State == VI_PLANT_STATUS_STATE_RUNNING && ps.Faults == 0.0);
    assert_true(ps.CmdAge == 8.0 * DT * 1e3);
}

static void test_out_of_range_parameters_are_refused(void **unused)
{
    (void)unused;
    vi_plant_node n;
    vi_plant_node_params p = params(1);
    p.lockstep_wait_s = 0.0;
    assert_int_not_equal(vi_plant_node_init(&n, &p), 0);
    p = params(1);
    p.startup_wait_s = NAN;
    assert_int_not_equal(vi_plant_node_init(&n, &p), 0);
    p = params(1);
    p.guard.watchdog_steps = 0;
    assert_int_not_equal(vi_plant_node_init(&n, &p), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_first_state_is_repeated_until_the_start_wait_ends),
        cmocka_unit_test(test_a_refused_first_command_ends_the_start_without_a_controller),
        cmocka_unit_test(test_lockstep_waits_for_the_command_of_its_own_state),
        cmocka_unit_test(test_refused_or_missing_commands_are_counted_by_the_watchdog),
        cmocka_unit_test(test_a_braked_plant_waits_one_step_then_a_release_resumes_the_handshake),
        cmocka_unit_test(test_real_time_ticks_on_an_absolute_clock_and_applies_the_latest_command),
        cmocka_unit_test(test_a_paced_lockstep_keeps_to_the_wall_clock_from_the_first_answer),
        cmocka_unit_test(test_plant_status_every_tenth_step_with_the_command_age),
        cmocka_unit_test(test_out_of_range_parameters_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
