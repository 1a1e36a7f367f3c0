/* The controller's node (firmware/core/ctrl_node.c) driven through scripted event sequences: each rule of the
 * protocol with exact counts (the lock-step and heartbeat cases of tests/bus/test_faults.py, as unit tests).
 * A recording mode stands in for ctrl_modes: it counts its calls and answers tau_i = q_i + f_x. Times are sums of
 * powers of two, so every comparison is exact in binary. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "core/ctrl_node.h"
#include "common/vi_error.h"
#include "common/vi_faults.h"

typedef struct {
    int inits, steps, fail_init;
    double q[7], f[3];
    uint32_t faults;
} recorder;

static int rec_init(void *self, const double q[7])
{
    (void)q;
    recorder *r = self;
    r->inits++;
    return r->fail_init;
}

static void rec_step(void *self, const double q[7], const double dq[7], const double f[3], uint32_t faults,
                     double tau[7], varimp_telemetry_t *tm)
{
    (void)dq;
    recorder *r = self;
    r->steps++;
    memcpy(r->q, q, sizeof r->q);
    memcpy(r->f, f, sizeof r->f);
    r->faults = faults;
    for (int i = 0; i < 7; ++i) tau[i] = q[i] + f[0];
    tm->state = 2;
}

static const vi_supervisor_params SUP = {.stale_ms = 15.625,
                                         .deadline_us = 500.0,
                                         .max_invalid_states = 4,
                                         .max_deadline_misses = 3,
                                         .wrench_timeout_ms = 62.5,
                                         .lockstep = 0};

static void start(vi_ctrl_node *n, recorder *r, int lockstep, double idle_exit_s)
{
    memset(r, 0, sizeof *r);
    vi_ctrl_node_params p = {.sup = SUP, .status_mode = 1, .door = 1, .idle_exit_s = idle_exit_s};
    p.sup.lockstep = lockstep;
    vi_ctrl_node_init(n, &p, (vi_ctrl_mode){r, rec_init, rec_step});
}

/* the start pose at plant step k, joint 1 at q1 */
static vi_joint_state_msg state(double k, double q1)
{
    vi_joint_state_msg js;
    memset(&js, 0, sizeof js);
    const double q0[7] = {0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785};
    memcpy(js.Q, q0, sizeof q0);
    js.Q[0] = q1;
    js.Step = k;
    js.PlantMode = VI_JOINT_STATE_PLANT_MODE_LOCKSTEP;
    return js;
}

static vi_ft_wrench_msg push(double fx)
{
    vi_ft_wrench_msg ft;
    memset(&ft, 0, sizeof ft);
    ft.Fx = fx;
    return ft;
}

/* the state of step k at t_s (NaN: lock-step) answered and, when a command, sent step_us after it came (status
 * counted when due): the answer */
static vi_ctrl_answer answer_step(vi_ctrl_node *n, double k, double t_s, double step_us, int *statuses)
{
    const vi_joint_state_msg js = state(k, 0.125);
    const vi_ctrl_answer a = vi_ctrl_node_on_state(n, 1, &js, t_s);
    if (a == VI_CTRL_COMMAND) {
        if (vi_ctrl_node_status_due(n, t_s)) {
            vi_ctrl_status_msg cs;
            vi_ctrl_node_status(n, t_s, &cs);
            ++*statuses;
        }
        vi_ctrl_node_sent(n, step_us);
    }
    return a;
}

static vi_ctrl_answer lockstep_step(vi_ctrl_node *n, double k, int *statuses)
{
    return answer_step(n, k, NAN, NAN, statuses);
}

static void test_lockstep_repeats_the_command_for_a_repeated_state_and_steps_once(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    int statuses = 0;
    assert_int_equal(lockstep_step(&n, 0, &statuses), VI_CTRL_COMMAND);
    const vi_torque_command_msg first = n.tc;
    for (int i = 0; i < 5; ++i)
        assert_int_equal(lockstep_step(&n, 0, &statuses), VI_CTRL_REPEAT); /* the plant's start repeats */
    assert_int_equal(r.inits, 1);
    assert_int_equal(r.steps, 1);
    assert_int_equal(n.answered, 1);
    assert_memory_equal(&n.tc, &first, sizeof first);
    assert_int_equal(lockstep_step(&n, 1, &statuses), VI_CTRL_COMMAND);
    assert_int_equal(r.steps, 2);
    assert_true(n.tc.StateStep == 1.0);
    assert_int_equal(statuses, 1); /* with the first answer only */
}

static void test_lockstep_heartbeat_every_tenth_answer_and_clock_from_the_steps(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    int statuses = 0, timed = 0;
    for (int k = 0; k < 25; ++k) {
        timed += vi_ctrl_node_times(&n, VI_JOINT_STATE_ID);
        assert_int_equal(lockstep_step(&n, k, &statuses), VI_CTRL_COMMAND);
        assert_int_equal(n.tm.utime_us, 1000 * k); /* the plant's step x 1 ms */
        assert_int_equal(n.tm.seq, k);
    }
    assert_int_equal(statuses, 3); /* answers 0, 10 and 20 */
    assert_int_equal(timed, 3);    /* the same states are timed */
    assert_false(vi_ctrl_node_times(&n, VI_FT_WRENCH_ID));
}

static void test_lockstep_wrench_is_heard_from_step_one_and_dies_after_its_timeout(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    int statuses = 0;
    const vi_ft_wrench_msg ft = push(4.0);
    vi_ctrl_node_on_wrench(&n, &ft, NAN); /* before any state */
    lockstep_step(&n, 0, &statuses);
    assert_true(r.f[0] == 0.0);
    vi_ctrl_node_on_wrench(&n, &ft, NAN); /* after step 0's state: still not heard */
    lockstep_step(&n, 1, &statuses);
    assert_true(r.f[0] == 0.0);
    vi_ctrl_node_on_wrench(&n, &ft, NAN); /* after step 1's: from step 1 */
    lockstep_step(&n, 2, &statuses);
    assert_true(r.f[0] == 4.0);
    assert_true(n.tc.Tau[0] == 0.125 + 4.0);
    lockstep_step(&n, 63, &statuses); /* 62 ms after step 1: holds (62.5 ms) */
    assert_true(r.f[0] == 4.0);
    lockstep_step(&n, 64, &statuses); /* 63 ms: the dead-man zeroes it */
    assert_true(r.f[0] == 0.0);
    lockstep_step(&n, 65, &statuses);
    assert_true(r.f[0] == 0.0); /* and it stays zero */
}

static void test_an_implausible_state_is_answered_safe_on_the_last_usable_state_with_the_status_at_once(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    int statuses = 0;
    lockstep_step(&n, 0, &statuses);
    lockstep_step(&n, 1, &statuses);
    vi_joint_state_msg bad = state(2, 0.125);
    bad.Qd[3] = 9.0; /* joint 4 beyond twice its speed */
    assert_int_equal(vi_ctrl_node_on_state(&n, 1, &bad, NAN), VI_CTRL_COMMAND);
    assert_true(vi_ctrl_node_status_due(&n, NAN)); /* answer 2: not a tenth, but safe */
    vi_ctrl_status_msg cs;
    vi_ctrl_node_status(&n, NAN, &cs);
    assert_true(cs.Faults == VI_FAULT_STATE_IMPLAUSIBLE && cs.BadJoint == 4 && cs.BadLimit == VI_LIMIT_SPEED);
    assert_true(cs.State == 3.0 && cs.Mode == 1.0); /* the door phase + 1 */
    assert_int_equal(r.steps, 3);
    assert_int_equal(r.faults, VI_FAULT_STATE_IMPLAUSIBLE); /* the mode ramps to safe */
    assert_true(n.tm.dq_rad_s[3] == 9.0);                   /* telemetry shows the state as it came */
    assert_true(r.q[0] == 0.125);                           /* the step ran on the last usable state */
    assert_int_equal(n.tm.bad_joint, 4);
}

static void test_refused_frames_are_missed_cycles_until_the_run_latches_invalid(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    int statuses = 0;
    lockstep_step(&n, 0, &statuses);
    for (int i = 1; i < 4; ++i) {
        assert_int_equal(vi_ctrl_node_on_state(&n, 0, NULL, NAN), VI_CTRL_NONE); /* a missed cycle: no answer */
        assert_int_equal(n.sup.faults, 0);
    }
    assert_int_equal(vi_ctrl_node_on_state(&n, 0, NULL, NAN), VI_CTRL_NONE);
    assert_int_equal(n.sup.faults, VI_FAULT_STATE_INVALID); /* the 4th in a row latches */
    assert_int_equal(r.steps, 1);
    /* the next usable state is answered, the mode stepping with the fault latched (it ramps to zero) */
    const vi_joint_state_msg js = state(1, 0.125);
    assert_int_equal(vi_ctrl_node_on_state(&n, 1, &js, NAN), VI_CTRL_COMMAND);
    assert_int_equal(r.steps, 2);
    assert_int_equal(r.faults, VI_FAULT_STATE_INVALID);
    assert_true(n.tc.StateStep == 1.0);
}

static void test_a_braked_plant_latches_and_the_mode_is_set_up_once(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    int statuses = 0;
    lockstep_step(&n, 0, &statuses);
    vi_joint_state_msg braked = state(1, 0.125);
    braked.PlantMode = VI_JOINT_STATE_PLANT_MODE_BRAKED;
    assert_int_equal(vi_ctrl_node_on_state(&n, 1, &braked, NAN), VI_CTRL_COMMAND);
    assert_int_equal(n.sup.faults, VI_FAULT_PLANT_BRAKED);
    assert_int_equal(r.inits, 1);
}

static void test_a_mode_that_cannot_start_fails_the_first_state(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    r.fail_init = 1;
    const vi_joint_state_msg js = state(0, 0.125);
    assert_int_equal(vi_ctrl_node_on_state(&n, 1, &js, NAN), VI_CTRL_FAILED);
    assert_int_equal(r.steps, 0);
}

static void test_lockstep_idle_exit_after_the_first_state_only(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, 0.5);
    int statuses = 0;
    assert_int_equal(vi_ctrl_node_idle(&n, NAN), 0); /* waiting for the plant: no exit */
    lockstep_step(&n, 0, &statuses);
    assert_int_equal(vi_ctrl_node_idle(&n, NAN), VI_CTRL_IDLE_EXIT);
    start(&n, &r, 1, -1.0);
    lockstep_step(&n, 0, &statuses);
    assert_int_equal(vi_ctrl_node_idle(&n, NAN), 0); /* no --idle-exit-s */
}

static void test_first_answer_is_reported_once(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    int firsts = 0;
    for (int k = 0; k < 3; ++k) {
        const vi_joint_state_msg js = state(k, 0.125);
        vi_ctrl_node_on_state(&n, 1, &js, NAN);
        firsts += vi_ctrl_node_sent(&n, NAN);
    }
    assert_int_equal(firsts, 1);
}

static void test_frames_from_the_bus_are_checked_decoded_and_refusals_counted(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 1, -1.0);
    vi_can_frame f;
    const vi_joint_state_msg js0 = state(0, 0.125);
    assert_int_equal(vi_joint_state_pack(&js0, 0, &f), VI_OK);
    assert_int_equal(vi_ctrl_node_on_frame(&n, &f, NAN), VI_CTRL_COMMAND);
    vi_ctrl_node_sent(&n, NAN);
    const vi_ft_wrench_msg ft = push(4.0);
    assert_int_equal(vi_ft_wrench_pack(&ft, 0, &f), VI_OK);
    assert_int_equal(vi_ctrl_node_on_frame(&n, &f, NAN), VI_CTRL_NONE); /* step 0's wrench: not heard */
    const vi_joint_state_msg js1 = state(1, 0.125);
    assert_int_equal(vi_joint_state_pack(&js1, 1, &f), VI_OK);
    f.data[5] ^= 0x40; /* a bit flipped on the way: the CRC refuses it, a missed cycle */
    assert_int_equal(vi_ctrl_node_on_frame(&n, &f, NAN), VI_CTRL_NONE);
    f.id = 0x7ff; /* an id of no message */
    assert_int_equal(vi_ctrl_node_on_frame(&n, &f, NAN), VI_CTRL_NONE);
    assert_int_equal(vi_joint_state_pack(&js1, 2, &f), VI_OK);
    assert_int_equal(vi_ctrl_node_on_frame(&n, &f, NAN), VI_CTRL_COMMAND);
    vi_ctrl_node_sent(&n, NAN);
    assert_int_equal(vi_ctrl_node_rejected(&n), 2);
    assert_int_equal(n.tm.can_rx_rejects, 2);
    assert_int_equal(r.steps, 2);
    assert_true(r.f[0] == 0.0); /* the wrench came before step 1 */
}

/* real time: a state every 1/1024 s at t = 1 + k / 1024 s, sent step_us after it came */
static vi_ctrl_answer realtime_step(vi_ctrl_node *n, int k, double step_us, int *statuses)
{
    return answer_step(n, k, 1.0 + k / 1024.0, step_us, statuses);
}

static void test_realtime_heartbeat_every_10_ms_and_while_silent(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 0, 1.0);
    int statuses = 0;
    for (int k = 0; k < 64; ++k) assert_int_equal(realtime_step(&n, k, 100.0, &statuses), VI_CTRL_COMMAND);
    /* a status with the first state, then with the first one 10 ms (10.24 periods) or more after the last status:
     * k = 0, 11, 22, 33, 44, 55 */
    assert_int_equal(statuses, 6);
    assert_int_equal(n.periods.n, 63);
    assert_true(vi_loop_periods_mean_s(&n.periods) == 1.0 / 1024.0);
    assert_int_equal(n.tm.utime_us, llround(1e6 * (1.0 + 63 / 1024.0))); /* the wall clock in real time */
    /* silent from k = 64 on: the heartbeat at k = 66, 77, 88 (10 ms after 55, 66, 77); stale from k = 79 */
    int beats = 0;
    const double last = 1.0 + 63 / 1024.0;
    for (int i = 1; i <= 32; ++i) {
        const double now = last + i / 1024.0;
        const int what = vi_ctrl_node_idle(&n, now);
        if (what & VI_CTRL_IDLE_STATUS) {
            vi_ctrl_status_msg cs;
            vi_ctrl_node_status(&n, now, &cs);
            beats++;
        }
    }
    assert_int_equal(beats, 3);
    assert_int_equal(n.sup.faults, VI_FAULT_STATE_STALE);
}

static void test_realtime_deadline_misses_latch_after_three_in_a_row(void **unused)
{
    (void)unused;
    vi_ctrl_node n;
    recorder r;
    start(&n, &r, 0, -1.0);
    int statuses = 0;
    realtime_step(&n, 0, 600.0, &statuses);
    realtime_step(&n, 1, 600.0, &statuses);
    realtime_step(&n, 2, 100.0, &statuses); /* the run is broken */
    for (int k = 3; k < 5; ++k) realtime_step(&n, k, 600.0, &statuses);
    assert_int_equal(n.sup.faults, 0);
    realtime_step(&n, 5, 600.0, &statuses);
    assert_int_equal(n.sup.faults, VI_FAULT_DEADLINE);
    assert_int_equal(n.sup.overruns, 5);
    assert_true(n.worst_us == 600.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lockstep_repeats_the_command_for_a_repeated_state_and_steps_once),
        cmocka_unit_test(test_lockstep_heartbeat_every_tenth_answer_and_clock_from_the_steps),
        cmocka_unit_test(test_lockstep_wrench_is_heard_from_step_one_and_dies_after_its_timeout),
        cmocka_unit_test(test_an_implausible_state_is_answered_safe_on_the_last_usable_state_with_the_status_at_once),
        cmocka_unit_test(test_refused_frames_are_missed_cycles_until_the_run_latches_invalid),
        cmocka_unit_test(test_a_braked_plant_latches_and_the_mode_is_set_up_once),
        cmocka_unit_test(test_a_mode_that_cannot_start_fails_the_first_state),
        cmocka_unit_test(test_lockstep_idle_exit_after_the_first_state_only),
        cmocka_unit_test(test_first_answer_is_reported_once),
        cmocka_unit_test(test_frames_from_the_bus_are_checked_decoded_and_refusals_counted),
        cmocka_unit_test(test_realtime_heartbeat_every_10_ms_and_while_silent),
        cmocka_unit_test(test_realtime_deadline_misses_latch_after_three_in_a_row),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
