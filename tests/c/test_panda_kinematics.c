/* Panda kinematics: hand-computed poses, the geometric Jacobian against central differences of the
 * forward kinematics, and the orientation error on hand-computed rotations. (FK against an independent
 * numpy product of DH transforms is in tests/py/test_kinematics.py.) */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "robot/panda_kinematics.h"

static void assert_near(double a, double b, double tol)
{
    if (!(fabs(a - b) <= tol)) fail_msg("%.15g != %.15g (tol %g)", a, b, tol);
}

static void rot_z(double angle, double R[9])
{
    const double c = cos(angle), s = sin(angle);
    const double r[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    memcpy(R, r, sizeof r);
}

static void test_fk_at_zero_by_hand(void **state)
{
    (void)state;
    /* q = 0: the a(4) and a(5) offsets cancel, a(7) = 0.088 sets x; z = 0.333 + 0.316 + 0.384 with the
     * flange 0.107 pointing down; the flange frame is the base frame turned by pi about x */
    const double q[7] = {0};
    double p[3], R[9];
    vi_panda_fk(q, VI_PANDA_FLANGE, p, R);
    assert_near(p[0], 0.088, 1e-12);
    assert_near(p[1], 0.0, 1e-12);
    assert_near(p[2], 0.926, 1e-12);
    const double R_want[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
    for (int i = 0; i < 9; ++i) assert_near(R[i], R_want[i], 1e-12);
    vi_panda_fk(q, VI_PANDA_TCP, p, R);
    assert_near(p[2], 0.926 - 0.1034, 1e-12);
    /* R = diag(1, -1, -1) RotZ(-pi/4) = [c s 0; s -c 0; 0 0 -1] with c = s = cos(pi/4) */
    const double c = sqrt(0.5);
    const double R_tcp[9] = {c, c, 0, c, -c, 0, 0, 0, -1};
    for (int i = 0; i < 9; ++i) assert_near(R[i], R_tcp[i], 1e-12);
}

static void test_jacobian_matches_central_differences(void **state)
{
    (void)state;
    uint32_t x = 7u;
    for (int trial = 0; trial < 200; ++trial) {
        double q[7];
        for (int i = 0; i < 7; ++i) {
            x = x * 1664525u + 1013904223u;
            q[i] = -2.5 + 5.0 * (x >> 8) / 16777216.0;
        }
        for (int frame = 0; frame < 2; ++frame) {
            double J[42];
            vi_panda_jacobian(q, (vi_panda_frame)frame, J);
            const double h = 1e-6;
            for (int j = 0; j < 7; ++j) {
                double qp[7], qm[7], pp[3], pm[3], Rp[9], Rm[9], w[3];
                memcpy(qp, q, sizeof q);
                memcpy(qm, q, sizeof q);
                qp[j] += h;
                qm[j] -= h;
                vi_panda_fk(qp, (vi_panda_frame)frame, pp, Rp);
                vi_panda_fk(qm, (vi_panda_frame)frame, pm, Rm);
                vi_orientation_error(Rp, Rm, w); /* ~ axis * angle of R+ R-^T for small steps */
                for (int r = 0; r < 3; ++r) {
                    assert_near(J[r * 7 + j], (pp[r] - pm[r]) / (2 * h), 1e-6);
                    assert_near(J[(r + 3) * 7 + j], w[r] / (2 * h), 1e-6);
                }
            }
        }
    }
}

static void test_orientation_error_by_hand(void **state)
{
    (void)state;
    double Rd[9], Re[9], o[3];
    rot_z(0.3, Rd);
    rot_z(0.0, Re);
    vi_orientation_error(Rd, Re, o); /* turn by +0.3 about z: o = (0, 0, sin 0.3) */
    assert_near(o[0], 0.0, 1e-15);
    assert_near(o[1], 0.0, 1e-15);
    assert_near(o[2], sin(0.3), 1e-15);
    rot_z(-1.0, Rd);
    rot_z(0.5, Re);
    vi_orientation_error(Rd, Re, o); /* from +0.5 to -1.0: -1.5 about z */
    assert_near(o[2], sin(-1.5), 1e-15);
    /* about x by 0.7 from the identity */
    const double c = cos(0.7), s = sin(0.7);
    const double Rx[9] = {1, 0, 0, 0, c, -s, 0, s, c}, I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    vi_orientation_error(Rx, I, o);
    assert_near(o[0], s, 1e-15);
    vi_orientation_error(I, Rx, o); /* the way back */
    assert_near(o[0], -s, 1e-15);
    vi_orientation_error(Rx, Rx, o);
    assert_near(o[0], 0.0, 1e-15);
    assert_near(o[1], 0.0, 1e-15);
    assert_near(o[2], 0.0, 1e-15);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fk_at_zero_by_hand),
        cmocka_unit_test(test_jacobian_matches_central_differences),
        cmocka_unit_test(test_orientation_error_by_hand),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
