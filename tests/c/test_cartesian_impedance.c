/* Cartesian impedance (eq. 25 + nullspace): the task torque is J^T (K e + D v_err), computed by hand
 * from the Jacobian; the nullspace term exerts no task-space force; orientation errors turn the hand. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "laws/cartesian_impedance.h"
#include "robot/panda_kinematics.h"

static const double q0[7] = {0.1, -0.4, 0.2, -2.2, 0.1, 1.9, 0.6};

static void base_input(vi_impedance_input *in)
{
    memset(in, 0, sizeof *in);
    memcpy(in->q_rad, q0, sizeof q0);
    vi_panda_fk(q0, VI_PANDA_TCP, in->O_p_d_m, in->O_R_d);
    for (int i = 0; i < 6; ++i) {
        in->K[7 * i] = i < 3 ? 800.0 : 30.0;
        in->D[7 * i] = i < 3 ? 40.0 : 2.0;
    }
    in->K[1] = in->K[6] = 200.0; /* anisotropic, coupled x-y stiffness */
}

static void test_task_torque_by_hand(void **state)
{
    (void)state;
    vi_impedance_params p = {.k_ns_Nm_rad = 0.0, .d_ns_Nms_rad = 0.0, .pinv_damping = 0.0};
    vi_impedance_input in;
    base_input(&in);
    in.O_p_d_m[0] += 0.01;
    in.O_p_d_m[1] -= 0.02;
    for (int i = 0; i < 7; ++i) in.dq_rad_s[i] = 0.05 * (i - 3);
    const double F_ff[6] = {1.5, -0.5, 0.25, 0.1, 0, -0.2}; /* eq. 24's feedforward passes straight into F */
    memcpy(in.O_F_ff, F_ff, sizeof F_ff);
    vi_impedance_output out;
    assert_int_equal(vi_impedance_step(&p, &in, &out), VI_OK);
    double J[42];
    vi_panda_jacobian(q0, VI_PANDA_TCP, J);
    double v[6] = {0}, F[6];
    for (int r = 0; r < 6; ++r)
        for (int j = 0; j < 7; ++j) v[r] -= J[7 * r + j] * in.dq_rad_s[j];
    const double e[6] = {0.01, -0.02, 0, 0, 0, 0};
    for (int r = 0; r < 6; ++r) {
        F[r] = F_ff[r];
        for (int c = 0; c < 6; ++c) F[r] += in.K[6 * r + c] * e[c] + in.D[6 * r + c] * v[c];
        assert_true(fabs(out.e[r] - e[r]) < 1e-12);
        assert_true(fabs(out.O_F[r] - F[r]) < 1e-9);
    }
    /* F_x = 1.5 + 800 * 0.01 + 200 * (-0.02) + D v */
    assert_true(fabs(F[0] - (1.5 + 8.0 - 4.0 + 40.0 * v[0])) < 1e-9);
    for (int j = 0; j < 7; ++j) {
        double tau = 0.0;
        for (int r = 0; r < 6; ++r) tau += J[7 * r + j] * F[r];
        assert_true(fabs(out.tau_Nm[j] - tau) < 1e-9);
    }
}

static void test_nullspace_term_exerts_no_task_force(void **state)
{
    (void)state;
    vi_impedance_params p = {.k_ns_Nm_rad = 10.0, .d_ns_Nms_rad = 2.0, .pinv_damping = 0.0};
    for (int i = 0; i < 7; ++i) p.q_ns_rad[i] = q0[i] + 0.3 * sin(i + 1.0);
    vi_impedance_input in;
    base_input(&in);
    memset(in.K, 0, sizeof in.K); /* task term off: tau is the nullspace torque alone */
    memset(in.D, 0, sizeof in.D);
    vi_impedance_output out;
    assert_int_equal(vi_impedance_step(&p, &in, &out), VI_OK);
    double norm = 0.0;
    for (int j = 0; j < 7; ++j) norm += out.tau_Nm[j] * out.tau_Nm[j];
    assert_true(sqrt(norm) > 0.1); /* the posture term acts ... */
    /* ... but J (M^-1-free) sees no task wrench: (J J^T)^-1 J tau = 0 */
    double J[42];
    vi_panda_jacobian(q0, VI_PANDA_TCP, J);
    double Jt_tau[6];
    for (int r = 0; r < 6; ++r) {
        Jt_tau[r] = 0.0;
        for (int j = 0; j < 7; ++j) Jt_tau[r] += J[7 * r + j] * out.tau_Nm[j];
        assert_true(fabs(Jt_tau[r]) < 1e-9);
    }
}

static void test_orientation_error_turns_the_hand(void **state)
{
    (void)state;
    vi_impedance_params p = {0};
    vi_impedance_input in;
    base_input(&in);
    /* desired: the current orientation turned by +0.1 rad about the base z axis */
    const double c = cos(0.1), s = sin(0.1), Rz[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    double R[9];
    memcpy(R, in.O_R_d, sizeof R);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            in.O_R_d[3 * i + j] = 0.0;
            for (int k = 0; k < 3; ++k) in.O_R_d[3 * i + j] += Rz[3 * i + k] * R[3 * k + j];
        }
    vi_impedance_output out;
    assert_int_equal(vi_impedance_step(&p, &in, &out), VI_OK);
    assert_true(fabs(out.e[5] - sin(0.1)) < 1e-12 && fabs(out.e[3]) < 1e-12 && fabs(out.e[4]) < 1e-12);
    assert_true(fabs(out.O_F[5] - 30.0 * sin(0.1)) < 1e-9);
}

static void test_nonfinite_input_refused(void **state)
{
    (void)state;
    vi_impedance_params p = {0};
    vi_impedance_input in;
    base_input(&in);
    in.dq_rad_s[3] = NAN;
    vi_impedance_output out;
    assert_int_equal(vi_impedance_step(&p, &in, &out), VI_E_NONFINITE);
    for (int j = 0; j < 7; ++j) assert_true(out.tau_Nm[j] == 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_task_torque_by_hand),
        cmocka_unit_test(test_nullspace_term_exerts_no_task_force),
        cmocka_unit_test(test_orientation_error_turns_the_hand),
        cmocka_unit_test(test_nonfinite_input_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
