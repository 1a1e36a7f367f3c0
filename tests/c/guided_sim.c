#include "guided_sim.h"

#include <math.h>
#include <string.h>

static const double kM = 2.0, kB = 5.0, kKh = 300.0, kKhv = 30.0, kDt = 1e-3;
static const int kSub = 10;
static const double kPi = 3.14159265358979323846;

static void disturbance(const sim_field *f, const double x[3], const double v[3], double d[3])
{
    if (f->paper2_repetitive) {
        const double s1 = sin(160.0 * x[0]), s2 = sin(80.0 * x[0]), c1 = cos(240.0 * x[1]), c2 = cos(40.0 * x[1]);
        d[0] = 28.0 * s1 * s1 * x[0] + 4.0 * s2 * s2 * v[0];
        d[1] = 28.0 * c1 * c1 * x[1] + 4.0 * c2 * c2 * v[1];
        d[2] = 0.0;
        return;
    }
    for (int i = 0; i < 3; ++i) d[i] = f->k_N_m * x[i] + f->b_Ns_m * v[i];
    if (f->periodic_N != 0.0) d[1] += f->periodic_N * sin(2.0 * kPi * x[0] / f->wavelength_m);
}

/* human target at time t on a circle of radius R and period T */
static void target_circle(double R, double T, double time, double p[3], double v[3], double a[3])
{
    const double w = 2.0 * kPi / T;
    p[0] = R * cos(w * time);
    p[1] = R * sin(w * time);
    p[2] = 0;
    v[0] = -R * w * sin(w * time);
    v[1] = R * w * cos(w * time);
    v[2] = 0;
    a[0] = -R * w * w * cos(w * time);
    a[1] = -R * w * w * sin(w * time);
    a[2] = 0;
}

/* arc back and forth along x: x = R sin(pi tau)... a smooth out-and-back of amplitude R over duration T */
static void target_arc(double R, double T, double time, double p[3], double v[3], double a[3])
{
    const double w = 2.0 * kPi / T;
    p[0] = R * 0.5 * (1.0 - cos(w * time));
    v[0] = R * 0.5 * w * sin(w * time);
    a[0] = R * 0.5 * w * w * cos(w * time);
    p[1] = 0.3 * p[0];
    v[1] = 0.3 * v[0];
    a[1] = 0.3 * a[0];
    p[2] = v[2] = a[2] = 0.0;
}

sim_result sim_run(sim_law law, const sim_task *task, const sim_field *field, const vi_adaptive_params *ap,
                   const vi_ilc_params *ip, const vi_velocity_law_params *vp)
{
    sim_result r;
    memset(&r, 0, sizeof r);
    double x[3], v[3], xh[3], vh[3], ah[3];
    const int repetitive = task->iterations > 0;
    if (repetitive && !task->circle_iterations)
        target_arc(task->radius_m, task->iteration_s[0], 0.0, xh, vh, ah);
    else
        target_circle(task->radius_m, repetitive ? task->iteration_s[0] : task->period_s, 0.0, xh, vh, ah);
    memcpy(x, xh, sizeof x);
    memcpy(v, vh, sizeof v);
    vi_admittance_params adm = {{kM, kM, kM}, {kB, kB, kB}, kDt};
    vi_admittance_state as;
    vi_admittance_init(&as, &adm, x, v);
    vi_guided_gains gains;
    vi_adaptive_init(&gains, NULL);
    vi_ilc_state ilc;
    memset(&ilc, 0, sizeof ilc);
    if (law == LAW_ILC) vi_ilc_init(&ilc, ip);

    double err2 = 0.0, d_err2 = 0.0, d2 = 0.0;
    long n = 0;
    const int segments = repetitive ? task->iterations : 1;
    for (int seg = 0; seg < segments; ++seg) {
        const double T = repetitive ? task->iteration_s[seg] : task->duration_s;
        const long steps = (long)(T / kDt);
        double seg_err2 = 0.0, seg_d_err2 = 0.0, seg_d2 = 0.0;
        if (law == LAW_ILC) vi_ilc_begin_iteration(&ilc);
        for (long k = 0; k < steps; ++k) {
            const double t = (double)k * kDt;
            if (repetitive && !task->circle_iterations)
                target_arc(task->radius_m, T, t, xh, vh, ah);
            else
                target_circle(task->radius_m, repetitive ? T : task->period_s, t, xh, vh, ah);
            double fh[3], xr[3], vr[3], u[3] = {0, 0, 0}, d[3];
            for (int i = 0; i < 3; ++i) fh[i] = kM * ah[i] + kB * vh[i] - kKh * (x[i] - xh[i]) - kKhv * (v[i] - vh[i]);
            vi_admittance_step(&as, &adm, fh, xr, vr);
            vi_guided_input in;
            memcpy(in.x_m, x, sizeof x);
            memcpy(in.dx_m_s, v, sizeof v);
            memcpy(in.x_r_m, xr, sizeof xr);
            memcpy(in.dx_r_m_s, vr, sizeof vr);
            vi_guided_output out;
            memset(&out, 0, sizeof out);
            if (law == LAW_VELOCITY) vi_velocity_law_step(vp, v, u);
            if (law == LAW_ADAPTIVE) {
                vi_adaptive_step(&gains, ap, &in, &out);
                memcpy(u, out.u_N, sizeof u);
            }
            if (law == LAW_ILC) {
                vi_ilc_step(&ilc, ip, &in, &out);
                memcpy(u, out.u_N, sizeof u);
            }
            disturbance(field, x, v, d);
            const double e2 = (x[0] - xh[0]) * (x[0] - xh[0]) + (x[1] - xh[1]) * (x[1] - xh[1]) +
                              (x[2] - xh[2]) * (x[2] - xh[2]);
            err2 += e2;
            seg_err2 += e2;
            n++;
            for (int i = 0; i < 3; ++i) {
                seg_d_err2 += (out.d_hat_N[i] - d[i]) * (out.d_hat_N[i] - d[i]);
                seg_d2 += d[i] * d[i];
            }
            if (k > steps / 2) {
                for (int i = 0; i < 3; ++i) {
                    d_err2 += (out.d_hat_N[i] - d[i]) * (out.d_hat_N[i] - d[i]);
                    d2 += d[i] * d[i];
                }
            }
            for (int s = 0; s < kSub; ++s) { /* plant, semi-implicit Euler at dt / kSub, f_h and u held */
                disturbance(field, x, v, d);
                for (int i = 0; i < 3; ++i) {
                    const double acc = (fh[i] + d[i] + u[i] - kB * v[i]) / kM;
                    v[i] += acc * kDt / kSub;
                    x[i] += v[i] * kDt / kSub;
                }
            }
        }
        const double seg_rms = sqrt(seg_err2 / (double)steps);
        const double seg_d_err = sqrt(seg_d_err2 / seg_d2);
        if (seg == 0) {
            r.rms_first_iter_m = seg_rms;
            r.d_err_first_iter = seg_d_err;
        }
        r.rms_last_iter_m = seg_rms;
        r.d_err_last_iter = seg_d_err;
    }
    r.rms_error_m = sqrt(err2 / (double)n);
    r.rms_d_err_rel = d2 > 0 ? sqrt(d_err2 / d2) : 0.0;
    if (law == LAW_ILC) vi_ilc_free(&ilc);
    return r;
}
