/* Energy tank: hand-computed steps, exact bookkeeping over long random runs, the lower bound, the cut. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "laws/energy_tank.h"

static const vi_tank_params params = {.T_low_J = 0.2, .T_high_J = 2.0, .dt_s = 1e-3};

static void diag6(double *M, double v)
{
    memset(M, 0, 36 * sizeof *M);
    for (int i = 0; i < 6; ++i) M[7 * i] = v;
}

static void test_hand_computed_step(void **state)
{
    (void)state;
    vi_tank_state s;
    assert_int_equal(vi_tank_init(&s, &params, 1.0), VI_OK);
    vi_tank_input in = {0};
    diag6(in.D, 50.0);
    diag6(in.K_var, 300.0);
    in.v_err[0] = -0.1; /* moving at +0.1 m/s along x with v_d = 0 */
    in.e[0] = 0.02;     /* 2 cm short of the target along x */
    vi_tank_output out;
    assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_OK);
    /* stored = dt * 50 * 0.01 = 5e-4 J; delivered = -dt * (300 * 0.02) * (-0.1) = 6e-4 J */
    assert_true(out.varying_on == 1);
    assert_true(fabs(out.stored_J - 5e-4) < 1e-15);
    assert_true(fabs(out.delivered_J - 6e-4) < 1e-15);
    assert_true(fabs(s.T_J - (1.0 + 5e-4 - 6e-4)) < 1e-15);
}

static void test_cut_exactly_when_it_would_fall_below_T_low(void **state)
{
    (void)state;
    vi_tank_state s;
    vi_tank_input in = {0};
    diag6(in.K_var, 1000.0);
    in.v_err[1] = -1.0;
    in.e[1] = 0.1; /* delivered = dt * 1000 * 0.1 * 1.0 = 0.1 J per step */
    vi_tank_output out;
    assert_int_equal(vi_tank_init(&s, &params, 0.3 + 1e-12), VI_OK); /* exactly one step's worth above T_l */
    assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_OK);
    assert_true(out.varying_on == 1);
    assert_true(fabs(s.T_J - 0.2) < 1e-11);
    assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_OK); /* the next would go below: cut */
    assert_true(out.varying_on == 0 && out.delivered_J == 0.0);
    assert_int_equal(s.cuts, 1);
    in.e[1] = -0.1; /* the varying spring now gives energy back: allowed even below T_l */
    assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_OK);
    assert_true(out.varying_on == 1 && out.delivered_J < 0.0);
}

static void test_no_storing_above_T_high(void **state)
{
    (void)state;
    vi_tank_state s;
    assert_int_equal(vi_tank_init(&s, &params, 2.0 - 1e-4), VI_OK);
    vi_tank_input in = {0};
    diag6(in.D, 1000.0);
    in.v_err[2] = 1.0; /* would store 1 J this step */
    vi_tank_output out;
    assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_OK);
    assert_true(fabs(out.spilled_J - (1.0 - 1e-4)) < 1e-12); /* all but 1e-4 J refused */
    assert_true(fabs(s.T_J - 2.0) < 1e-15);
    assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_OK);
    assert_true(out.spilled_J == out.stored_J && s.T_J == 2.0);
    /* energy the varying stiffness gives back is refused above T_u too */
    memset(in.D, 0, sizeof in.D);
    diag6(in.K_var, 1000.0);
    in.e[2] = 0.1; /* delivered = -dt * (1000 * 0.1) * 1.0 = -0.1 J: given back */
    assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_OK);
    assert_true(out.varying_on == 1 && fabs(out.delivered_J + 0.1) < 1e-15 && fabs(out.spilled_J - 0.1) < 1e-15);
    assert_true(s.T_J == 2.0);
}

static void test_long_random_runs_balance_and_respect_T_low(void **state)
{
    (void)state;
    uint64_t x = 88172645463325252ULL;
#define RAND() (x ^= x << 13, x ^= x >> 7, x ^= x << 17, (double)(x >> 11) / 9007199254740992.0 * 2.0 - 1.0)
    for (int run = 0; run < 20; ++run) {
        vi_tank_state s;
        const double T0 = 0.2 + 0.5 * (RAND() + 1.0);
        assert_int_equal(vi_tank_init(&s, &params, T0), VI_OK);
        vi_tank_input in = {0};
        for (int k = 0; k < 100000; ++k) {
            for (int i = 0; i < 36; ++i) in.K_var[i] = 0.0;
            /* odd runs drain the tank (the error opposes the velocity error, the varying part stiffens),
             * even runs mix signs: the varying part may also be negative and give energy back */
            const double drain = (run % 2) ? 0.1 : 0.0;
            for (int i = 0; i < 6; ++i) {
                in.v_err[i] = 0.3 * RAND();
                in.e[i] = 0.05 * RAND() - drain * in.v_err[i];
                in.K_var[7 * i] = (run % 2) ? 800.0 * (RAND() + 1.0) : 800.0 * RAND();
            }
            diag6(in.D, (run % 2 ? 0.5 : 5.0) * (RAND() + 1.0));
            vi_tank_output out;
            assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_OK);
            assert_true(s.T_J >= params.T_low_J - 1e-12 && s.T_J <= params.T_high_J + 1e-12); /* T_l <= T0 <= T_u */
        }
        const double balance = T0 + s.stored_J - s.delivered_J - s.spilled_J;
        assert_true(fabs(s.T_J - balance) <= 1e-9 * (1.0 + fabs(s.stored_J) + fabs(s.delivered_J)));
        assert_true(s.T_J <= params.T_high_J + 1e-12);
        if (run % 2) assert_true(s.cuts > 0); /* the cut was exercised */
    }
#undef RAND
}

static void test_refusals(void **state)
{
    (void)state;
    vi_tank_state s;
    const vi_tank_params bad = {.T_low_J = 1.0, .T_high_J = 0.5, .dt_s = 1e-3};
    assert_int_equal(vi_tank_init(&s, &bad, 1.0), VI_E_ARG);
    assert_int_equal(vi_tank_init(&s, &params, NAN), VI_E_ARG);
    assert_int_equal(vi_tank_init(&s, &params, 1.0), VI_OK);
    vi_tank_input in = {0};
    in.e[0] = NAN;
    diag6(in.K_var, 1.0);
    vi_tank_output out;
    assert_int_equal(vi_tank_step(&s, &params, &in, &out), VI_E_NONFINITE);
    assert_true(out.varying_on == 0 && s.T_J == 1.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hand_computed_step),
        cmocka_unit_test(test_cut_exactly_when_it_would_fall_below_T_low),
        cmocka_unit_test(test_no_storing_above_T_high),
        cmocka_unit_test(test_long_random_runs_balance_and_respect_T_low),
        cmocka_unit_test(test_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
