/* The joint-state plausibility check: hand-picked states at, inside and beyond each joint's limits plus the
 * margins, NaN and Inf, and the values a plant's clip into the DBC range produces (+-8.388608 rad,
 * +-83.88608 rad/s). The limit tables themselves are checked against the URDF in tests/py/test_plant.py. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "robot/panda_limits.h"

static const double Q0[7] = {0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785}; /* the start pose */

/* q at the start pose, dq zero: each case changes one joint */
static void at_start(double q[7], double dq[7])
{
    memcpy(q, Q0, sizeof Q0);
    memset(dq, 0, 7 * sizeof *dq);
}

/* the check's verdict, the joint it names and the limit it names (both untouched when the state passes) */
static void expect(const double q[7], const double dq[7], int rc, int joint, vi_limit limit)
{
    int j = -1, lim = -1;
    assert_int_equal(vi_panda_state_check(q, dq, &j, &lim), rc);
    assert_int_equal(j, rc == VI_OK ? -1 : joint);
    assert_int_equal(lim, rc == VI_OK ? -1 : (int)limit);
}

static void test_start_pose_and_edges_pass(void **state)
{
    (void)state;
    double q[7], dq[7];
    at_start(q, dq);
    expect(q, dq, VI_OK, 0, VI_LIMIT_NONE);
    for (int i = 0; i < 7; ++i) {
        double qi[7], dqi[7];
        at_start(qi, dqi);
        qi[i] = VI_PANDA_Q_MAX_RAD[i] + 0.19;     /* inside the 0.2 rad margin */
        dqi[i] = -2.0 * VI_PANDA_DQ_MAX_RAD_S[i]; /* exactly twice the rated speed */
        expect(qi, dqi, VI_OK, 0, VI_LIMIT_NONE);
        qi[i] = VI_PANDA_Q_MIN_RAD[i] - 0.19;
        expect(qi, dqi, VI_OK, 0, VI_LIMIT_NONE);
    }
}

static void test_beyond_each_limit_names_the_joint(void **state)
{
    (void)state;
    for (int i = 0; i < 7; ++i) {
        double q[7], dq[7];
        at_start(q, dq);
        q[i] = VI_PANDA_Q_MAX_RAD[i] + 0.21;
        expect(q, dq, VI_E_RANGE, i, VI_LIMIT_POSITION_HIGH);
        q[i] = VI_PANDA_Q_MIN_RAD[i] - 0.21;
        expect(q, dq, VI_E_RANGE, i, VI_LIMIT_POSITION_LOW);
        q[i] = Q0[i];
        dq[i] = 2.0 * VI_PANDA_DQ_MAX_RAD_S[i] * 1.01;
        expect(q, dq, VI_E_RANGE, i, VI_LIMIT_SPEED);
        dq[i] = -83.88608; /* a velocity clipped to the DBC's lower end */
        expect(q, dq, VI_E_RANGE, i, VI_LIMIT_SPEED);
    }
    /* the first offender is named: joint 3's position before joint 5's velocity */
    double q[7], dq[7];
    at_start(q, dq);
    q[2] = 8.388607;
    dq[4] = 9.0;
    expect(q, dq, VI_E_RANGE, 2, VI_LIMIT_POSITION_HIGH);
}

static void test_nan_and_inf_are_refused(void **state)
{
    (void)state;
    for (int i = 0; i < 7; ++i) {
        double q[7], dq[7];
        at_start(q, dq);
        q[i] = NAN;
        expect(q, dq, VI_E_NONFINITE, i, VI_LIMIT_NONFINITE);
        q[i] = Q0[i];
        dq[i] = -INFINITY;
        expect(q, dq, VI_E_NONFINITE, i, VI_LIMIT_NONFINITE);
    }
}

static void test_clipped_positions_are_out_of_every_range(void **state)
{
    (void)state;
    /* a plant clips a position beyond the DBC range (or a NaN, via fmax) to +-8.388608 rad */
    for (int i = 0; i < 7; ++i)
        for (int s = -1; s <= 1; s += 2) {
            double q[7], dq[7];
            at_start(q, dq);
            q[i] = s * 8.388608;
            expect(q, dq, VI_E_RANGE, i, s < 0 ? VI_LIMIT_POSITION_LOW : VI_LIMIT_POSITION_HIGH);
        }
}

/* The FR3's wrist (joint 6) runs from 0.5445 to 4.5169 rad, the Panda's from -0.0175 to 3.7525 (declared/fr3.toml,
 * panda.toml): 4.3 rad is plausible on an FR3 only, 0.2 rad on a Panda only; joint 5 at 10 rad/s is within twice the
 * FR3's 5.26 rad/s and beyond twice the Panda's 2.61. */
static void test_each_arm_is_checked_against_its_own_limits(void **state)
{
    (void)state;
    const vi_arm_limits *panda = &VI_ARM_LIMITS[VI_ARM_PANDA], *fr3 = &VI_ARM_LIMITS[VI_ARM_FR3];
    double q[7], dq[7];
    int j = -1, lim = -1;
    at_start(q, dq);
    q[5] = 4.3;
    assert_int_equal(vi_arm_state_check(fr3, q, dq, &j, &lim), VI_OK);
    assert_int_equal(vi_arm_state_check(panda, q, dq, &j, &lim), VI_E_RANGE);
    assert_int_equal(j, 5);
    assert_int_equal(lim, VI_LIMIT_POSITION_HIGH);
    q[5] = 0.2;
    assert_int_equal(vi_arm_state_check(panda, q, dq, NULL, NULL), VI_OK);
    assert_int_equal(vi_arm_state_check(fr3, q, dq, &j, &lim), VI_E_RANGE);
    assert_int_equal(lim, VI_LIMIT_POSITION_LOW);
    at_start(q, dq);
    dq[4] = 10.0;
    assert_int_equal(vi_arm_state_check(fr3, q, dq, NULL, NULL), VI_OK);
    assert_int_equal(vi_arm_state_check(panda, q, dq, &j, &lim), VI_E_RANGE);
    assert_int_equal(lim, VI_LIMIT_SPEED);
    /* the Panda's table is the one vi_panda_state_check applies */
    assert_true(panda->q_max_rad[5] == VI_PANDA_Q_MAX_RAD[5] && panda->tau_rate_max_Nm_s == VI_PANDA_TAU_RATE_MAX_NM_S);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_start_pose_and_edges_pass),
                                       cmocka_unit_test(test_each_arm_is_checked_against_its_own_limits),
                                       cmocka_unit_test(test_beyond_each_limit_names_the_joint),
                                       cmocka_unit_test(test_nan_and_inf_are_refused),
                                       cmocka_unit_test(test_clipped_positions_are_out_of_every_range)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
