/* The guided step (firmware/app/guided_step.h): the law's force is eq. 24 of the TCP velocity by hand,
 * iterations are counted by paper 2's rule (still for iteration_still_s ends one, moving begins the next),
 * a force beyond the bound is refused and flagged, and the transparent base puts no spring on the TCP. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "app/guided_step.h"
#include "guided_params.h"
#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "robot/panda_kinematics.h"

static const double q0[7] = {0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785};

/* guided, at q0, at rest */
static void start(vi_guided_state *s, const vi_guided_params *p, vi_guided_step_input *in)
{
    assert_int_equal(vi_guided_init(s, p, q0), VI_OK);
    memset(in, 0, sizeof *in);
    memcpy(in->q_rad, q0, sizeof q0);
    in->follow = 1;
}

static void test_velocity_law_by_hand_and_iterations(void **state)
{
    (void)state;
    const vi_guided_params p = guided_test_params(VI_LAW_VELOCITY, VI_BASE_TRANSPARENT, q0);
    vi_guided_state s;
    vi_guided_step_input in;
    start(&s, &p, &in);
    vi_guided_step_output out;
    double J[42];
    vi_panda_jacobian(q0, VI_PANDA_TCP, J);
    unsigned seen[4] = {0};
    /* moving 1 s (joint 1 at 0.1 rad/s), still 1 s, moving 1 s: two iterations */
    for (int k = 0; k < 3000; ++k) {
        const int moving = k < 1000 || k >= 2000;
        in.dq_rad_s[0] = moving ? 0.1 : 0.0;
        assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
        if (k == 500) {
            for (int i = 0; i < 3; ++i) {
                const double v = J[7 * i] * 0.1;
                const double u = -fmin(500.0 * exp(-3.0 * fabs(v)), 50.0) * v; /* eq. 24 */
                assert_true(fabs(out.O_u_N[i] - u) < 1e-12);
            }
        }
        if (k == 999 || k == 1400 || k == 1999 || k == 2999) seen[(k + 1) / 1000 - (k == 1400)] = out.iteration;
    }
    assert_int_equal(seen[1], 1);   /* first pass */
    assert_int_equal(seen[0], 1);   /* still for 0.4 s: not over yet, same iteration */
    assert_int_equal(seen[2], 1);   /* still for 1 s: over, the next has not begun */
    assert_int_equal(seen[3], 2);   /* moving again: the second */
    vi_guided_free(&s);
}

static void test_bound_and_transparent_base(void **state)
{
    (void)state;
    vi_guided_params p = guided_test_params(VI_LAW_OFF, VI_BASE_TRANSPARENT, q0);
    vi_guided_state s;
    vi_guided_step_input in;
    start(&s, &p, &in);
    in.q_rad[0] += 0.05; /* the TCP off the reference, at rest: the transparent base pulls nothing back */
    vi_guided_step_output out;
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    for (int i = 0; i < 3; ++i) assert_true(fabs(out.impedance.O_F[i]) < 1e-12);
    p.base = VI_BASE_ADMITTANCE;  /* the admittance base does */
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    assert_true(fabs(out.impedance.O_F[1]) > 10.0);
    in.O_f_h_N[2] = 100.0;        /* beyond the 60 N bound: not followed, flagged, not latched */
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    assert_true(out.faults & VI_FAULT_WRENCH_BOUND);
    assert_true(fabs(s.O_v_r_m_s[2]) < 1e-9);  /* not followed (rounding of eq. 5 at rest only) */
    in.O_f_h_N[2] = 0.0;
    assert_int_equal(vi_guided_step(&s, &p, &in, &out), VI_OK);
    assert_false(out.faults & VI_FAULT_WRENCH_BOUND);
    vi_guided_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_velocity_law_by_hand_and_iterations),
        cmocka_unit_test(test_bound_and_transparent_base),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
