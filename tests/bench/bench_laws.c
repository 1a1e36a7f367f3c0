/* Step-time benchmark of every control law and of the full door-mode controller step: each call is
 * timed on CLOCK_MONOTONIC over 100,000 steps (the full step: 5 rounds of them); median, p99, p99.9 and
 * max in microseconds, as JSON. */
#define _GNU_SOURCE
#include <math.h>
#include <sched.h>
#include <sys/mman.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "core/door_step.h"
#include "laws/guided_laws.h"
#include "robot/panda_kinematics.h"

enum { STEPS = 100000 };
static double samples[STEPS];
static volatile double sink;

static double now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec * 1e-3;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static int first = 1;
static void report(const char *name)
{
    qsort(samples, STEPS, sizeof *samples, cmp);
    printf("%s\n    \"%s\": {\"median_us\": %.3f, \"p99_us\": %.3f, \"p999_us\": %.3f, \"max_us\": %.3f}",
           first ? "" : ",", name, samples[STEPS / 2], samples[STEPS * 99 / 100], samples[STEPS * 999 / 1000],
           samples[STEPS - 1]);
    first = 0;
}

#define TIME_LOOP(name, ...)                   \
    do {                                       \
        for (long k = 0; k < STEPS; ++k) {     \
            const double t = 1e-3 * (double)k; \
            (void)t;                           \
            const double t0 = now_us();        \
            __VA_ARGS__;                       \
            samples[k] = now_us() - t0;        \
        }                                      \
        report(name);                          \
    } while (0)

static vi_gmr_model gmr;
static vi_lqr_table lqr;

static void make_gmr(int K)
{
    static vi_gmr_params p;
    memset(&p, 0, sizeof p);
    p.components = K;
    p.input_dim = 3;
    p.l_diag_min = 1e-2;
    p.cond_max = 1e3;
    p.eig_max = 10.0;
    for (int k = 0; k < K; ++k) {
        p.weight[k] = 1.0 / K;
        p.mean[k][0] = 0.3 + 0.1 * k;
        p.mean[k][1] = 0.05 * k;
        p.mean[k][2] = 0.5;
        const double chol[6] = {0.9 - 0.1 * k, 0.1, 0.5 + 0.05 * k, 0.0, 0.1, 0.3};
        for (int i = 0; i < 6; ++i) p.mean[k][3 + i] = chol[i];
        for (int i = 0; i < 9; ++i) p.cov[k][9 * i + i] = i < 3 ? 0.01 : 0.001;
        p.cov[k][3] = p.cov[k][27] = 0.002;
    }
    int bad;
    if (vi_gmr_init(&gmr, &p, &bad) != 0) exit(1);
}

/* As the controller runs when deployed: memory locked, SCHED_FIFO, one core. Each is tried; the JSON
 * says which held (an unprivileged run measures the same code with more jitter). */
static void realtime_setup(int *locked, int *fifo, int *pinned)
{
    *locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    struct sched_param sp = {.sched_priority = 80};
    *fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
    cpu_set_t set;
    CPU_ZERO(&set);
    const char *cpu = getenv("VARIMP_BENCH_CPU"); /* default: the last core */
    CPU_SET((size_t)(cpu ? atoi(cpu) : (int)sysconf(_SC_NPROCESSORS_ONLN) - 1), &set);
    *pinned = sched_setaffinity(0, sizeof set, &set) == 0;
}

int main(void)
{
    int locked, fifo, pinned;
    realtime_setup(&locked, &fifo, &pinned);
    make_gmr(5);
    if (vi_lqr_table_init(&lqr, 1e-3, 1.0, 1e12, 1201) != 0) return 1;
    const double q0[7] = {0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785};
    double q[7], dq[7] = {0.1, -0.1, 0.05, 0.2, -0.1, 0.1, 0.3}, p[3], R[9], J[42], cds[9], K[9], D[9];
    memcpy(q, q0, sizeof q);
    printf("{\"benchmark\": \"laws\", \"steps\": %d, \"mlockall\": %s, \"sched_fifo\": %s, \"pinned\": %s, \"laws\": {",
           STEPS, locked ? "true" : "false", fifo ? "true" : "false", pinned ? "true" : "false");

    TIME_LOOP("panda_fk", {
        q[0] = q0[0] + 0.1 * sin(t);
        vi_panda_fk(q, VI_PANDA_TCP, p, R);
        sink += p[0];
    });
    TIME_LOOP("panda_jacobian", {
        q[0] = q0[0] + 0.1 * sin(t);
        vi_panda_jacobian(q, VI_PANDA_TCP, J);
        sink += J[3];
    });
    TIME_LOOP("gmr_cds_K5", {
        const double x[3] = {0.3 + 0.2 * sin(t), 0.1 * cos(t), 0.5};
        vi_gmr_cds(&gmr, x, cds, NULL);
        sink += cds[0];
    });
    TIME_LOOP("lqr_table_gains", {
        const double Q[9] = {0.5 + 0.3 * sin(t), 0.1, 0, 0.1, 0.4, 0.05, 0, 0.05, 0.3};
        vi_lqr_gains(&lqr, Q, 1e-6, K, D);
        sink += K[0];
    });
    TIME_LOOP("scaled_impedance_case2", {
        const double Q[9] = {0.5 + 0.3 * sin(t), 0.1, 0, 0.1, 0.4, 0.05, 0, 0.05, 0.3};
        vi_impedance_scaled(Q, 1040.37, 0.7071, K, D);
        sink += D[0];
    });
    vi_impedance_params ip = {.k_ns_Nm_rad = 10, .d_ns_Nms_rad = 6, .pinv_damping = 1e-3};
    memcpy(ip.q_ns_rad, q0, sizeof q0);
    vi_impedance_input ii;
    memset(&ii, 0, sizeof ii);
    memcpy(ii.q_rad, q0, sizeof q0);
    memcpy(ii.dq_rad_s, dq, sizeof dq);
    vi_panda_fk(q0, VI_PANDA_TCP, ii.O_p_d_m, ii.O_R_d);
    for (int i = 0; i < 6; ++i) {
        ii.K[7 * i] = 500;
        ii.D[7 * i] = 30;
    }
    vi_impedance_output io;
    TIME_LOOP("cartesian_impedance", {
        ii.q_rad[0] = q0[0] + 0.1 * sin(t);
        vi_impedance_step(&ip, &ii, &io);
        sink += io.tau_Nm[0];
    });
    vi_tank_params tp = {0.2, 5.0, 1e-3};
    vi_tank_state ts;
    vi_tank_init(&ts, &tp, 1.0);
    vi_tank_input ti;
    memset(&ti, 0, sizeof ti);
    for (int i = 0; i < 6; ++i) {
        ti.D[7 * i] = 30;
        ti.K_var[7 * i] = 100;
    }
    vi_tank_output to;
    TIME_LOOP("energy_tank", {
        ti.v_err[0] = 0.1 * sin(t);
        ti.e[0] = 0.01 * cos(t);
        vi_tank_step(&ts, &tp, &ti, &to);
        sink += ts.T_J;
    });
    vi_output_chain_params cp;
    vi_output_chain_panda(&cp, 1e-3);
    vi_output_chain_state cs;
    vi_output_chain_init(&cs);
    double tau[7] = {1, 2, 3, 4, 1, 1, 1}, tau_out[7];
    TIME_LOOP("output_chain", {
        tau[0] = 5 * sin(t);
        vi_output_chain_step(&cs, &cp, tau, 0, tau_out);
        sink += tau_out[0];
    });

    const vi_admittance_params ap = {{2, 2, 2}, {5, 5, 5}, 1e-3};
    vi_admittance_state as;
    const double x0[3] = {0, 0, 0};
    vi_admittance_init(&as, &ap, x0, NULL);
    double xr[3], vr[3];
    TIME_LOOP("admittance_reference", {
        const double f[3] = {sin(t), cos(t), 0};
        vi_admittance_step(&as, &ap, f, xr, vr);
        sink += xr[0];
    });
    const vi_velocity_law_params vp = {{500, 500, 500}, {3, 3, 3}, {50, 50, 50}};
    double u[3];
    TIME_LOOP("velocity_based", {
        const double v[3] = {0.1 * sin(t), 0.1, 0};
        vi_velocity_law_step(&vp, v, u);
        sink += u[0];
    });
    const vi_adaptive_params adp = {{1e4, 1e4, 1e4}, {1e3, 1e3, 1e3}, {100, 100, 100}, {5, 5, 5}, 1e-3};
    vi_guided_gains gg;
    vi_adaptive_init(&gg, NULL);
    vi_guided_input gi = {{0.1, 0, 0}, {0.1, 0, 0}, {0.1, 0, 0}, {0.1, 0, 0}};
    vi_guided_output go;
    TIME_LOOP("adaptive_learning", {
        gi.dx_m_s[0] = 0.1 * sin(t);
        vi_adaptive_step(&gg, &adp, &gi, &go);
        sink += go.u_N[0];
    });
    const vi_ilc_params ilp = {{1, 1, 1}, {0.1, 0.1, 0.1}, {0.1, 0.1, 0.1}, {5, 5, 5}, 1.0, 0.01, 24.0, 1e-3, 0.0, 0.0,
                               0};
    vi_ilc_state il;
    if (vi_ilc_init(&il, &ilp) != 0) return 1;
    vi_ilc_begin_iteration(&il);
    TIME_LOOP("iterative_learning", {
        gi.dx_m_s[0] = 0.1 * sin(t);
        vi_ilc_step(&il, &ilp, &gi, &go);
        sink += go.u_N[0];
    });
    vi_ilc_free(&il);
    const vi_ilc_params ilp_path = {
        {8, 8, 8}, {0.4, 0.4, 0.4}, {0.4, 0.4, 0.4}, {20, 20, 20}, 0.02, 0.02, 24.0, 1e-3, 4e-5, 2.0, 0};
    if (vi_ilc_init(&il, &ilp_path) != 0) return 1;
    vi_ilc_begin_iteration(&il);
    TIME_LOOP("iterative_learning_by_path", {
        gi.dx_m_s[0] = 0.1 * sin(t);
        vi_ilc_step(&il, &ilp_path, &gi, &go);
        sink += go.u_N[0];
    });
    vi_ilc_free(&il);

    vi_door_params dp;
    memset(&dp, 0, sizeof dp);
    dp.impedance_case = VI_CASE_GMR_LQR;
    dp.r = 1e-6;
    for (int i = 0; i < 3; ++i) dp.q_rot[i] = 1e-4;
    for (int i = 0; i < 3; ++i) dp.K_c[7 * i] = 300;
    dp.impedance = ip;
    dp.tank = tp;
    vi_output_chain_panda(&dp.chain, 1e-3);
    vi_door_state ds;
    memset(&ds, 0, sizeof ds);
    ds.gmr = &gmr;
    ds.lqr = &lqr;
    vi_tank_init(&ds.tank, &dp.tank, 1.0);
    vi_output_chain_init(&ds.chain);
    vi_door_input di;
    memset(&di, 0, sizeof di);
    memcpy(di.q_rad, q0, sizeof q0);
    memcpy(di.dq_rad_s, dq, sizeof dq);
    vi_panda_fk(q0, VI_PANDA_TCP, di.O_p_d_m, di.O_R_d);
    vi_door_output dout;
    /* The full step in ROUNDS rounds of STEPS: on a shared VM the p99.9 of a round moves with what else
     * runs (a host interrupt of ~10-30 us on 0.1 % of steps sets it), so each round's statistics are kept
     * and the round with the median p99.9 is the reported one. */
    enum { ROUNDS = 5 };
    double p999[ROUNDS], med[ROUNDS], p99[ROUNDS], mx[ROUNDS];
    for (int r = 0; r < ROUNDS; ++r) {
        for (long k = 0; k < STEPS; ++k) {
            const double t = 1e-3 * (double)k;
            const double t0 = now_us();
            di.q_rad[0] = q0[0] + 0.1 * sin(t);
            di.O_p_d_m[0] = 0.3 + 0.1 * sin(0.5 * t);
            vi_door_step(&ds, &dp, &di, &dout);
            sink += dout.tau_Nm[0];
            samples[k] = now_us() - t0;
        }
        qsort(samples, STEPS, sizeof *samples, cmp);
        med[r] = samples[STEPS / 2];
        p99[r] = samples[STEPS * 99 / 100];
        p999[r] = samples[STEPS * 999 / 1000];
        mx[r] = samples[STEPS - 1];
    }
    int order[ROUNDS];
    for (int r = 0; r < ROUNDS; ++r) order[r] = r;
    for (int a = 0; a < ROUNDS; ++a)
        for (int b = a + 1; b < ROUNDS; ++b)
            if (p999[order[b]] < p999[order[a]]) {
                const int tmp = order[a];
                order[a] = order[b];
                order[b] = tmp;
            }
    const int m = order[ROUNDS / 2];
    printf(
        ",\n    \"full_door_step_case1\": {\"median_us\": %.3f, \"p99_us\": %.3f, \"p999_us\": %.3f, \"max_us\": %.3f, "
        "\"rounds\": %d, \"round_p999_us\": [",
        med[m], p99[m], p999[m], mx[m], ROUNDS);
    for (int r = 0; r < ROUNDS; ++r) printf("%s%.3f", r ? ", " : "", p999[r]);
    printf("], \"round_median_us\": [");
    for (int r = 0; r < ROUNDS; ++r) printf("%s%.3f", r ? ", " : "", med[r]);
    printf("]}");
    printf("\n}}\n");
    return 0;
}
