/* The full door-mode controller step: zero heap allocations over 100,000 steps in every impedance case
 * (malloc and friends are interposed and counted), every command finite and within the Panda's limits,
 * Case 1 gains equal to the LQR of the GMR's CDS, and the tank's cut taking the varying torque out. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "core/door_step.h"
#include "core/door_task.h"
#include "core/guided_step.h"
#include "guided_params.h"
#include "common/vi_faults.h"
#include "common/vi_error.h"
#include "robot/panda_dynamics.h"
#include "robot/panda_kinematics.h"

/* ---- allocation counter: this executable's malloc family wraps glibc's ---- */
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
extern void __libc_free(void *);
static volatile int counting;
static volatile long allocations;
void *malloc(size_t n)
{
    if (counting) allocations++;
    return __libc_malloc(n);
}
void *calloc(size_t a, size_t b)
{
    if (counting) allocations++;
    return __libc_calloc(a, b);
}
void *realloc(void *p, size_t n)
{
    if (counting) allocations++;
    return __libc_realloc(p, n);
}
void *memalign(size_t a, size_t n)
{
    if (counting) allocations++;
    return __libc_memalign(a, n);
}
void *aligned_alloc(size_t a, size_t n)
{
    if (counting) allocations++;
    return __libc_memalign(a, n);
}
int posix_memalign(void **out, size_t a, size_t n)
{
    if (counting) allocations++;
    *out = __libc_memalign(a, n);
    return *out ? 0 : 12;
}
void free(void *p) { __libc_free(p); }

static vi_gmr_model gmr;
static vi_lqr_table lqr;
static const double q0[7] = {0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785};

/* Two components along x; outputs: a Cholesky factor varying along x. */
static void make_gmr(void)
{
    static vi_gmr_params p;
    memset(&p, 0, sizeof p);
    p.components = 2;
    p.input_dim = 3;
    p.l_diag_min = 1e-2;
    p.cond_max = 1e3;
    p.eig_max = 10.0;
    const double chol[2][6] = {{0.9, 0.1, 0.5, 0.0, 0.1, 0.3}, {0.4, -0.1, 0.8, 0.05, 0.0, 0.5}};
    for (int k = 0; k < 2; ++k) {
        p.weight[k] = 0.5;
        p.mean[k][0] = 0.3 + 0.3 * k;
        p.mean[k][2] = 0.5;
        for (int i = 0; i < 6; ++i) p.mean[k][3 + i] = chol[k][i];
        for (int i = 0; i < 9; ++i) p.cov[k][9 * i + i] = i < 3 ? 0.01 : 0.001;
        p.cov[k][9 * 0 + 3] = p.cov[k][9 * 3 + 0] = 0.002 * (k ? -1 : 1); /* L11 varies with x */
    }
    int bad;
    assert_int_equal(vi_gmr_init(&gmr, &p, &bad), VI_OK);
}

static void make_params(vi_door_params *p, vi_impedance_case c)
{
    memset(p, 0, sizeof *p);
    p->impedance_case = c;
    p->r = 1e-6;
    p->scale = 1040.37;
    p->zeta = 1.0 / sqrt(2.0);
    const double Q[9] = {0.5, 0, 0, 0, 0.3, 0, 0, 0, 0.4};
    memcpy(p->Q_const, Q, sizeof Q);
    for (int i = 0; i < 3; ++i) p->q_rot[i] = 1e-4;
    for (int i = 0; i < 3; ++i) p->K_c[7 * i] = 300.0;
    for (int i = 3; i < 6; ++i) p->K_c[7 * i] = 5.0;
    p->impedance.k_ns_Nm_rad = 10.0;
    p->impedance.d_ns_Nms_rad = 2.0 * sqrt(10.0);
    memcpy(p->impedance.q_ns_rad, q0, sizeof q0);
    p->impedance.pinv_damping = 1e-3;
    p->tank = (vi_tank_params){.T_low_J = 0.2, .T_high_J = 5.0, .dt_s = 1e-3};
    vi_output_chain_panda(&p->chain, 1e-3);
}

static void init_state(vi_door_state *s, const vi_door_params *p, double T0)
{
    memset(s, 0, sizeof *s);
    s->gmr = &gmr;
    s->lqr = &lqr;
    vi_output_chain_init(&s->chain);
    assert_int_equal(vi_tank_init(&s->tank, &p->tank, T0), VI_OK);
}

static int setup(void **state)
{
    (void)state;
    make_gmr();
    return vi_lqr_table_init(&lqr, 1e-3, 1.0, 1e12, 1201) == VI_OK ? 0 : -1;
}

static void test_no_allocation_in_100k_steps_of_every_case(void **state)
{
    (void)state;
    for (int c = 1; c <= 4; ++c) { /* the three cases with eq. 25, and Case 1 with eq. 24's feedforward */
        vi_door_params p;
        make_params(&p, (vi_impedance_case)(c == 4 ? 1 : c));
        p.law = c == 4 ? VI_DOOR_LAW_EQ24 : VI_DOOR_LAW_EQ25;
        vi_door_state s;
        init_state(&s, &p, 1.0);
        vi_door_input in;
        memset(&in, 0, sizeof in);
        double prev[7] = {0};
        /* the door task runs beside it (its plan is not fed in: the freeze toggles below are wanted) */
        const vi_door_task_params tp = {{0.46, 0.3}, 0.4, 0.3,  1.0,  20.0, 0.05, 0.005, 0.01, 0.1,
                                        0.2,         0.2, 0.05, 1e-3, 0,    0.0,  0.0,   0.0};
        vi_door_task_state ts;
        double p0[3], R0[9];
        vi_panda_fk(q0, VI_PANDA_TCP, p0, R0);
        assert_int_equal(vi_door_task_init(&ts, &tp, p0, R0), VI_OK);
        allocations = 0;
        counting = 1;
        for (long k = 0; k < 100000; ++k) {
            const double t = 1e-3 * (double)k;
            for (int i = 0; i < 7; ++i) {
                in.q_rad[i] = q0[i] + 0.2 * sin(0.7 * t + i);
                in.dq_rad_s[i] = 0.14 * cos(0.7 * t + i);
            }
            double R[9];
            vi_panda_fk(q0, VI_PANDA_TCP, in.O_p_d_m, R);
            memcpy(in.O_R_d, R, sizeof R);
            in.O_p_d_m[0] += 0.05 * sin(0.3 * t);
            in.O_v_d[0] = 0.015 * cos(0.3 * t);
            in.O_a_d[0] = -0.0045 * sin(0.3 * t);
            in.gmr_frozen = (int)((k / 5000) % 2);
            vi_door_task_output task;
            vi_door_task_step(&ts, &tp, in.O_p_d_m, in.dq_rad_s, &task);
            vi_door_output out;
            vi_door_step(&s, &p, &in, &out);
            for (int i = 0; i < 7; ++i) {
                if (!(isfinite(out.tau_Nm[i]) && fabs(out.tau_Nm[i]) <= p.chain.tau_max_Nm[i] &&
                      fabs(out.tau_Nm[i] - prev[i]) <= 1.0 + 1e-12))
                    fail_msg("case %d step %ld joint %d: %g", c, k, i, out.tau_Nm[i]);
                prev[i] = out.tau_Nm[i];
            }
        }
        counting = 0;
        printf("case %d: %ld allocations in 100000 steps, tank %.3f J, chain faults 0x%x\n", c, allocations, s.tank.T_J,
               s.chain.faults);
        assert_int_equal(allocations, 0);
    }
    /* the door task with the hinge estimate, through a whole opening of a door whose hinge sits 3 cm off in x and y
     * (the hand on the real arc): its circle fit is nine running sums, nothing allocated */
    const vi_door_task_params ep = {{0.5, 0.3}, 0.4, 0.3,  1.0,  2.0, 0.05, 0.005, 0.01, 0.1,
                                    0.2,        0.2, 0.05, 1e-3, 1,   0.03, 0.3,   0.1};
    double h[3];
    vi_door_handle(&ep, 0.0, h);
    const double R0[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1}, c[2] = {0.53, 0.33}, R = hypot(h[0] - c[0], h[1] - c[1]);
    vi_door_task_state es;
    assert_int_equal(vi_door_task_init(&es, &ep, h, R0), VI_OK);
    double hand[3] = {h[0], h[1], h[2]}, v[3] = {0, 0, 0};
    vi_door_task_output eo;
    allocations = 0;
    counting = 1;
    for (int k = 0; k < 6000; ++k) {
        vi_door_task_step(&es, &ep, hand, v, &eo);
        const double dx = eo.O_p_d_m[0] - c[0], dy = eo.O_p_d_m[1] - c[1], d = hypot(dx, dy);
        v[0] = (c[0] + R * dx / d - hand[0]) / 1e-3;
        v[1] = (c[1] + R * dy / d - hand[1]) / 1e-3;
        hand[0] = c[0] + R * dx / d;
        hand[1] = c[1] + R * dy / d;
    }
    counting = 0;
    assert_true(es.fit_used && es.phase == VI_DOOR_DONE);
    assert_int_equal(allocations, 0);
    /* the counter itself works */
    counting = 1;
    void *volatile probe = malloc(16);
    counting = 0;
    free(probe);
    assert_int_equal(allocations, 1);
}

static void test_no_allocation_in_100k_guided_and_hold_steps(void **state)
{
    (void)state;
    vi_guided_params gp = guided_test_params(VI_LAW_ILC, VI_BASE_ADMITTANCE, q0);
    /* the law with the most state: the profile is allocated at init, not after */
    gp.ilc = (vi_ilc_params){
        {8, 8, 8}, {0.4, 0.4, 0.4}, {0.4, 0.4, 0.4}, {20, 20, 20}, 0.02, 0.02, 24.0, 1e-3, 4e-5, 1.0, 500};
    gp.impedance.k_ns_Nm_rad = 10;
    gp.impedance.d_ns_Nms_rad = 2;
    for (int follow = 0; follow <= 1; ++follow) {
        vi_guided_state gs;
        assert_int_equal(vi_guided_init(&gs, &gp, q0), VI_OK);
        gp.base = follow ? VI_BASE_TRANSPARENT : VI_BASE_ADMITTANCE;
        vi_guided_step_input in;
        memset(&in, 0, sizeof in);
        in.follow = follow;
        allocations = 0;
        counting = 1;
        for (long k = 0; k < 100000; ++k) {
            const double t = 1e-3 * (double)k;
            for (int i = 0; i < 7; ++i) {
                in.q_rad[i] = q0[i] + 0.05 * sin(0.7 * t + i);
                in.dq_rad_s[i] = 0.035 * cos(0.7 * t + i);
            }
            in.O_f_h_N[1] = 10.0 * sin(0.5 * t);
            in.O_f_h_N[0] = (k % 20000 == 0) ? 1e3 : 0.0; /* now and then beyond the bound: refused, flagged */
            vi_guided_step_output out;
            vi_guided_step(&gs, &gp, &in, &out);
            for (int i = 0; i < 7; ++i)
                if (!(isfinite(out.tau_Nm[i]) && fabs(out.tau_Nm[i]) <= gp.chain.tau_max_Nm[i]))
                    fail_msg("%s step %ld joint %d: %g", follow ? "guided" : "hold", k, i, out.tau_Nm[i]);
        }
        counting = 0;
        printf("%s: %ld allocations in 100000 steps (%u iterations)\n", follow ? "guided ILC, transparent" : "hold",
               allocations, gs.iteration);
        vi_guided_free(&gs);
        assert_int_equal(allocations, 0);
    }
}

static void test_case1_gains_are_the_lqr_of_the_gmr_cds(void **state)
{
    (void)state;
    vi_door_params p;
    make_params(&p, VI_CASE_GMR_LQR);
    vi_door_state s;
    init_state(&s, &p, 1.0);
    vi_door_input in;
    memset(&in, 0, sizeof in);
    memcpy(in.q_rad, q0, sizeof q0);
    vi_panda_fk(q0, VI_PANDA_TCP, in.O_p_d_m, in.O_R_d);
    vi_door_output out;
    assert_int_equal(vi_door_step(&s, &p, &in, &out), VI_OK);
    double cds[9], K[9], D[9];
    assert_int_equal(vi_gmr_cds(&gmr, in.O_p_d_m, cds, NULL), VI_OK);
    assert_int_equal(vi_lqr_gains(&lqr, cds, 1e-6, K, D), VI_OK);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            assert_true(fabs(out.K[6 * i + j] - K[3 * i + j]) < 1e-9);
            assert_true(fabs(out.D[6 * i + j] - D[3 * i + j]) < 1e-9);
        }
    /* Case 2 on the same CDS: K = 1040.37 CDS */
    make_params(&p, VI_CASE_GMR_SCALED);
    init_state(&s, &p, 1.0);
    assert_int_equal(vi_door_step(&s, &p, &in, &out), VI_OK);
    assert_true(fabs(out.K[0] - 1040.37 * cds[0]) < 1e-9 && fabs(out.K[1] - 1040.37 * cds[1]) < 1e-9);
}

static void test_empty_tank_takes_the_varying_torque_out(void **state)
{
    (void)state;
    vi_door_params p;
    make_params(&p, VI_CASE_GMR_LQR);
    vi_door_state s;
    init_state(&s, &p, 0.2); /* at T_l: nothing to pay with */
    vi_door_input in;
    memset(&in, 0, sizeof in);
    memcpy(in.q_rad, q0, sizeof q0);
    /* move the TCP along +x (the joint with the largest x-effect) towards a target further along +x:
     * the varying spring then does positive work on the robot, which the empty tank cannot pay */
    double J[42];
    vi_panda_jacobian(q0, VI_PANDA_TCP, J);
    int best = 0;
    for (int j = 1; j < 7; ++j)
        if (fabs(J[j]) > fabs(J[best])) best = j;
    in.dq_rad_s[best] = J[best] > 0 ? 0.2 : -0.2;
    vi_panda_fk(q0, VI_PANDA_TCP, in.O_p_d_m, in.O_R_d);
    in.O_p_d_m[0] += 0.03;
    vi_door_output out;
    int cut_seen = 0;
    for (int k = 0; k < 50 && !cut_seen; ++k) {
        vi_door_step(&s, &p, &in, &out);
        cut_seen = !out.tank.varying_on;
    }
    assert_true(cut_seen);
    assert_true(out.status & VI_STATUS_TANK_DEPLETED);
    assert_int_equal(out.faults, 0);
    assert_true(out.K[0] == p.K_c[0]);
    /* the torque before the chain equals the impedance with K_c alone */
    vi_impedance_input imp;
    memset(&imp, 0, sizeof imp);
    memcpy(imp.q_rad, in.q_rad, sizeof imp.q_rad);
    memcpy(imp.dq_rad_s, in.dq_rad_s, sizeof imp.dq_rad_s);
    memcpy(imp.O_p_d_m, in.O_p_d_m, sizeof imp.O_p_d_m);
    memcpy(imp.O_R_d, in.O_R_d, sizeof imp.O_R_d);
    memcpy(imp.K, p.K_c, sizeof imp.K);
    memcpy(imp.D, out.D, sizeof imp.D);
    vi_impedance_output ref;
    assert_int_equal(vi_impedance_step(&p.impedance, &imp, &ref), VI_OK);
    for (int j = 0; j < 7; ++j) assert_true(fabs(out.impedance.tau_Nm[j] - ref.tau_Nm[j]) < 1e-9);
    assert_true(s.tank.T_J >= 0.2 - 1e-12);
}

/* paper 1's GMR input is the measured TCP position; gmr_desired takes the planner's desired one instead */
/* Paper 1's law, by hand at a moving state: eq. 25 (the default) is F = -D J dq + K e whatever the planner's v_d;
 * eq. 24 is F = Lambda a_d + mu v_d + D (v_d - J dq) + K e, its feedforward vi_panda_task_feedforward's (checked
 * against pinocchio in tests/py/test_dynamics.py); tau = J^T F + the nullspace term, which the task torque
 * differences below cancel. Case 3 (constant CDS), the tank full: K and D are the same in both. */
static void test_eq25_and_eq24_by_hand(void **state)
{
    (void)state;
    vi_door_input in;
    memset(&in, 0, sizeof in);
    for (int i = 0; i < 7; ++i) {
        in.q_rad[i] = q0[i] + 0.05 * sin(i + 1.0);
        in.dq_rad_s[i] = 0.2 * cos(2.0 * i);
    }
    double R[9];
    vi_panda_fk(q0, VI_PANDA_TCP, in.O_p_d_m, R);
    memcpy(in.O_R_d, R, sizeof R);
    const double v_d[6] = {-0.05, 0.03, 0, 0, 0, -0.2}, a_d[6] = {0.02, -0.04, 0, 0, 0, 0.1};
    memcpy(in.O_v_d, v_d, sizeof v_d);
    memcpy(in.O_a_d, a_d, sizeof a_d);
    vi_door_output out[3];
    for (int law = 0; law < 3; ++law) { /* eq. 25, eq. 24, and eq. 25 with v_d = a_d = 0 */
        vi_door_params p;
        make_params(&p, VI_CASE_CONST_LQR);
        p.law = law == 1 ? VI_DOOR_LAW_EQ24 : VI_DOOR_LAW_EQ25;
        p.chain.rate_max_Nm_s = 1e9; /* the first step: no rate limit between the two */
        vi_door_state s;
        init_state(&s, &p, 1.0);
        vi_door_input x = in;
        if (law == 2) memset(x.O_v_d, 0, sizeof x.O_v_d), memset(x.O_a_d, 0, sizeof x.O_a_d);
        assert_int_equal(vi_door_step(&s, &p, &x, &out[law]), VI_OK);
    }
    for (int j = 0; j < 7; ++j) assert_true(fabs(out[0].tau_Nm[j] - out[2].tau_Nm[j]) == 0.0); /* eq. 25 ignores v_d */
    double J[42], p_m[3], Rm[9], Jdq[6] = {0}, F_ff[6];
    vi_panda_fk_jacobian(in.q_rad, VI_PANDA_TCP, p_m, Rm, J);
    for (int r = 0; r < 6; ++r)
        for (int j = 0; j < 7; ++j) Jdq[r] += J[7 * r + j] * in.dq_rad_s[j];
    assert_int_equal(vi_panda_task_feedforward(in.q_rad, in.dq_rad_s, VI_PANDA_TCP, v_d, a_d, F_ff), VI_OK);
    double F25[6], F24[6];
    for (int r = 0; r < 6; ++r) {
        double Ke = 0.0, DJdq = 0.0, Dvd = 0.0;
        for (int c = 0; c < 6; ++c) {
            Ke += out[0].K[6 * r + c] * out[0].impedance.e[c];
            DJdq += out[0].D[6 * r + c] * Jdq[c];
            Dvd += out[0].D[6 * r + c] * v_d[c];
        }
        F25[r] = -DJdq + Ke;
        F24[r] = F_ff[r] + Dvd - DJdq + Ke;
        assert_true(fabs(out[0].impedance.O_F[r] - F25[r]) < 1e-9);
        assert_true(fabs(out[1].impedance.O_F[r] - F24[r]) < 1e-9);
    }
    for (int j = 0; j < 7; ++j) { /* the torques differ by J^T (F24 - F25) */
        double d = 0.0;
        for (int r = 0; r < 6; ++r) d += J[7 * r + j] * (F24[r] - F25[r]);
        assert_true(fabs(out[1].impedance.tau_Nm[j] - out[0].impedance.tau_Nm[j] - d) < 1e-9);
    }
    /* the feedforward is not small: Lambda a_d alone is some newtons here */
    assert_true(fabs(F_ff[0]) + fabs(F_ff[1]) > 0.1);
}

static void test_gmr_input_measured_or_desired(void **state)
{
    (void)state;
    vi_door_input in;
    memset(&in, 0, sizeof in);
    memcpy(in.q_rad, q0, sizeof q0);
    double p_meas[3], R[9];
    vi_panda_fk(q0, VI_PANDA_TCP, p_meas, R);
    memcpy(in.O_p_d_m, p_meas, sizeof p_meas);
    memcpy(in.O_R_d, R, sizeof R);
    in.O_p_d_m[0] += 0.2; /* the plan runs 20 cm ahead along x, where the model's CDS differs */
    double cds_meas[9], cds_des[9];
    assert_int_equal(vi_gmr_cds(&gmr, p_meas, cds_meas, NULL), VI_OK);
    assert_int_equal(vi_gmr_cds(&gmr, in.O_p_d_m, cds_des, NULL), VI_OK);
    assert_true(fabs(cds_meas[0] - cds_des[0]) > 1e-3);
    for (int desired = 0; desired <= 1; ++desired) {
        vi_door_params p;
        make_params(&p, VI_CASE_GMR_SCALED);
        p.gmr_desired = desired;
        vi_door_state s;
        init_state(&s, &p, 1.0);
        vi_door_output out;
        assert_int_equal(vi_door_step(&s, &p, &in, &out), VI_OK);
        const double *cds = desired ? cds_des : cds_meas;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) assert_true(fabs(out.K[6 * i + j] - 1040.37 * cds[3 * i + j]) < 1e-9);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_no_allocation_in_100k_steps_of_every_case),
        cmocka_unit_test(test_no_allocation_in_100k_guided_and_hold_steps),
        cmocka_unit_test(test_case1_gains_are_the_lqr_of_the_gmr_cds),
        cmocka_unit_test(test_gmr_input_measured_or_desired),
        cmocka_unit_test(test_eq25_and_eq24_by_hand),
        cmocka_unit_test(test_empty_tank_takes_the_varying_torque_out),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
