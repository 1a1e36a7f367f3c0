/* The output chain: saturation, rate limit, NaN latching into a safe ramp to zero, reset. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "laws/output_chain.h"

static void test_saturation_and_rate_limit(void **state)
{
    (void)state;
    vi_output_chain_params p;
    vi_output_chain_panda(&p, 1e-3);
    vi_output_chain_state s;
    vi_output_chain_init(&s);
    const double want[7] = {100, -100, 0.5, -0.5, 20, -20, 0.0};
    double out[7];
    assert_int_equal(vi_output_chain_step(&s, &p, want, 0, out), VI_OK);
    /* 1 Nm per 1 ms step at most */
    const double first[7] = {1, -1, 0.5, -0.5, 1, -1, 0};
    for (int i = 0; i < 7; ++i) assert_true(fabs(out[i] - first[i]) < 1e-12);
    for (int k = 0; k < 200; ++k) assert_int_equal(vi_output_chain_step(&s, &p, want, 0, out), VI_OK);
    const double settled[7] = {87, -87, 0.5, -0.5, 12, -12, 0};
    for (int i = 0; i < 7; ++i) assert_true(fabs(out[i] - settled[i]) < 1e-12);
    assert_true(s.saturated > 0 && s.faults == 0);
}

static void test_nan_latches_a_safe_ramp_to_zero(void **state)
{
    (void)state;
    vi_output_chain_params p;
    vi_output_chain_panda(&p, 1e-3);
    vi_output_chain_state s;
    vi_output_chain_init(&s);
    double tau[7] = {5, 5, 5, 5, 5, 5, 5}, out[7];
    for (int k = 0; k < 10; ++k) vi_output_chain_step(&s, &p, tau, 0, out);
    tau[2] = NAN;
    assert_int_equal(vi_output_chain_step(&s, &p, tau, 0, out), VI_E_NONFINITE);
    assert_true(s.faults & VI_FAULT_NONFINITE_COMMAND);
    for (int i = 0; i < 7; ++i) assert_true(isfinite(out[i]) && fabs(out[i] - 4.0) < 1e-12); /* ramping down */
    tau[2] = 5.0; /* healthy again: the fault stays latched */
    for (int k = 0; k < 10; ++k) assert_int_equal(vi_output_chain_step(&s, &p, tau, 0, out), VI_OK);
    for (int i = 0; i < 7; ++i) assert_true(fabs(out[i]) < 1e-12);
    vi_output_chain_reset(&s);
    assert_int_equal(vi_output_chain_step(&s, &p, tau, 0, out), VI_OK);
    assert_true(fabs(out[0] - 1.0) < 1e-12);
}

static void test_external_fault_and_random_inputs_stay_in_limits(void **state)
{
    (void)state;
    vi_output_chain_params p;
    vi_output_chain_panda(&p, 1e-3);
    vi_output_chain_state s;
    vi_output_chain_init(&s);
    uint32_t x = 1u;
    double prev[7] = {0}, out[7], tau[7];
    for (int k = 0; k < 100000; ++k) {
        for (int i = 0; i < 7; ++i) {
            x = x * 1664525u + 1013904223u;
            tau[i] = ((double)(x >> 8) / 16777216.0 - 0.5) * 400.0;
            if ((x & 0xFFF) == 7) tau[i] = (x & 1) ? INFINITY : NAN;
        }
        const uint32_t fault = (k == 50000) ? VI_FAULT_STATE_STALE : 0;
        vi_output_chain_step(&s, &p, tau, fault, out);
        for (int i = 0; i < 7; ++i) {
            assert_true(isfinite(out[i]) && fabs(out[i]) <= p.tau_max_Nm[i]);
            assert_true(fabs(out[i] - prev[i]) <= 1.0 + 1e-12);
            prev[i] = out[i];
        }
        if ((s.faults & VI_FAULT_NONFINITE_COMMAND) && k % 1000 == 999) vi_output_chain_reset(&s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_saturation_and_rate_limit),
        cmocka_unit_test(test_nan_latches_a_safe_ramp_to_zero),
        cmocka_unit_test(test_external_fault_and_random_inputs_stay_in_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
