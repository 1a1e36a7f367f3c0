/* LQR gain table and the scaled (Case 2) impedance: hand-computed cases and refusals.
 * (The table against scipy's DARE on the full 6x6 problem is in tests/py/test_lqr.py.) */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "laws/lqr_gains.h"

static vi_lqr_table table;

static void assert_rel(double a, double b, double tol)
{
    if (!(fabs(a - b) <= tol * fabs(b))) fail_msg("%.15g != %.15g (rel tol %g)", a, b, tol);
}

static void test_scalar_dare_limits(void **state)
{
    (void)state;
    double k, d, res;
    /* dt -> 0: the continuous solution k = sqrt(s), d = sqrt(2 k) (unit mass), error O(dt) */
    assert_int_equal(vi_lqr_scalar_dare(1e-6, 1e6, &k, &d, &res), VI_OK);
    assert_rel(k, 1000.0, 1e-4);
    assert_rel(d, sqrt(2000.0), 1e-4);
    assert_true(res < 1e-9);
    assert_int_equal(vi_lqr_scalar_dare(0.0, 1e6, &k, &d, &res), VI_E_ARG);
    assert_int_equal(vi_lqr_scalar_dare(1e-3, -1.0, &k, &d, &res), VI_E_ARG);
    assert_int_equal(vi_lqr_scalar_dare(1e-3, NAN, &k, &d, &res), VI_E_ARG);
}

static void test_table_interpolates_and_clamps(void **state)
{
    (void)state;
    assert_int_equal(vi_lqr_table_init(&table, 1e-3, 1.0, 1e12, 1201), VI_OK);
    assert_true(table.max_rel_residual < 1e-9);
    for (double s = 3.3; s < 1e12; s *= 7.7) {
        double k, d, k_ref, d_ref;
        assert_int_equal(vi_lqr_table_gains(&table, s, &k, &d), VI_OK);
        assert_int_equal(vi_lqr_scalar_dare(1e-3, s, &k_ref, &d_ref, NULL), VI_OK);
        assert_rel(k, k_ref, 1e-5);
        assert_rel(d, d_ref, 1e-5);
    }
    double k_lo, d_lo, k, d;
    assert_int_equal(vi_lqr_table_gains(&table, 1.0, &k_lo, &d_lo), VI_OK);
    assert_int_equal(vi_lqr_table_gains(&table, 0.01, &k, &d), VI_E_RANGE); /* clamped to the low end */
    assert_rel(k, k_lo, 1e-12);
    assert_int_equal(vi_lqr_table_gains(&table, NAN, &k, &d), VI_E_NONFINITE);
    assert_int_equal(vi_lqr_table_init(&table, 1e-3, 10.0, 1.0, 100), VI_E_ARG);
    assert_int_equal(vi_lqr_table_init(&table, 1e-3, 1.0, 1e12, VI_LQR_TABLE_MAX_POINTS + 1), VI_E_ARG);
    assert_int_equal(vi_lqr_table_init(&table, 1e-3, 1.0, 1e12, 1201), VI_OK);
}

static void test_gains_of_a_diagonal_Q_are_the_scalar_gains(void **state)
{
    (void)state;
    const double Q[9] = {0.5, 0, 0, 0, 0.02, 0, 0, 0, 2.0}, r = 1e-6;
    double K[9], D[9];
    assert_int_equal(vi_lqr_gains(&table, Q, r, K, D), VI_OK);
    for (int i = 0; i < 3; ++i) {
        double k, d;
        assert_int_equal(vi_lqr_scalar_dare(1e-3, Q[4 * i] / r, &k, &d, NULL), VI_OK);
        assert_rel(K[4 * i], k, 1e-5);
        assert_rel(D[4 * i], d, 1e-5);
    }
    assert_true(fabs(K[1]) < 1e-9 && fabs(D[5]) < 1e-9);
    const double not_spd[9] = {1, 0, 0, 0, -0.1, 0, 0, 0, 1};
    assert_int_equal(vi_lqr_gains(&table, not_spd, r, K, D), VI_E_RANGE);
    assert_true(K[0] == 0.0 && D[8] == 0.0);
    const double nan_q[9] = {1, 0, 0, 0, NAN, 0, 0, 0, 1};
    assert_int_equal(vi_lqr_gains(&table, nan_q, r, K, D), VI_E_NONFINITE);
}

static void test_scaled_impedance_case2_by_hand(void **state)
{
    (void)state;
    /* Q with eigenvalues 0.9 and 0.1 in the x-y plane (axes at 45 deg) and 0.4 on z: K = 1040.37 Q, and
     * D = 2 zeta V sqrt(diag(k)) V^T with zeta = 1/sqrt(2): in the 45-degree frame the two k's are
     * 1040.37 * 0.9 and 1040.37 * 0.1, so D_xx = D_yy = sqrt(2) (sqrt(k1) + sqrt(k2)) / 2 and
     * D_xy = sqrt(2) (sqrt(k1) - sqrt(k2)) / 2. */
    const double Q[9] = {0.5, 0.4, 0, 0.4, 0.5, 0, 0, 0, 0.4}, c = 1040.37, zeta = 1.0 / sqrt(2.0);
    double K[9], D[9];
    assert_int_equal(vi_impedance_scaled(Q, c, zeta, K, D), VI_OK);
    for (int i = 0; i < 9; ++i) assert_true(fabs(K[i] - c * Q[i]) <= 1e-9 * c);
    const double s1 = sqrt(c * 0.9), s2 = sqrt(c * 0.1);
    assert_rel(D[0], sqrt(2.0) * (s1 + s2) / 2, 1e-12);
    assert_rel(D[4], sqrt(2.0) * (s1 + s2) / 2, 1e-12);
    assert_rel(D[1], sqrt(2.0) * (s1 - s2) / 2, 1e-12);
    assert_rel(D[8], sqrt(2.0) * sqrt(c * 0.4), 1e-12);
    assert_true(fabs(D[2]) < 1e-9);
    assert_int_equal(vi_impedance_scaled(Q, -1.0, zeta, K, D), VI_E_RANGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scalar_dare_limits),
        cmocka_unit_test(test_table_interpolates_and_clamps),
        cmocka_unit_test(test_gains_of_a_diagonal_Q_are_the_scalar_gains),
        cmocka_unit_test(test_scaled_impedance_case2_by_hand),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
