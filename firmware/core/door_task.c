#include "core/door_task.h"

#include <math.h>
#include <string.h>

#include "common/vi_error.h"
#include "common/vi_finite.h"

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

void vi_door_handle(const vi_door_task_params *p, double theta, double O_p_m[3])
{
    O_p_m[0] = p->hinge_m[0] - p->radius_m * sin(theta);
    O_p_m[1] = p->hinge_m[1] - p->radius_m * cos(theta);
    O_p_m[2] = p->handle_z_m;
}

int vi_circle_fit(const double S[9], double c[2], double *r)
{
    /* [x2 xy x; xy y2 y; x y n] (D E F)^T = -(xz yz z) */
    const double a = S[0], b = S[1], d = S[2], e = S[3], f = S[4], n = S[5];
    const double r0 = -S[6], r1 = -S[7], r2 = -S[8];
    const double det = a * (d * n - f * f) - b * (b * n - f * e) + e * (b * f - d * e);
    const double scale = (a + d) * (a + d) * n;
    if (!(n >= 3.0) || !(fabs(det) > 1e-12 * scale) || !isfinite(det)) return 0;
    const double D = (r0 * (d * n - f * f) - b * (r1 * n - f * r2) + e * (r1 * f - d * r2)) / det;
    const double E = (a * (r1 * n - f * r2) - r0 * (b * n - f * e) + e * (b * r2 - r1 * e)) / det;
    const double F = (a * (d * r2 - r1 * f) - b * (b * r2 - r1 * e) + r0 * (b * f - d * e)) / det;
    c[0] = -0.5 * D;
    c[1] = -0.5 * E;
    const double rr = c[0] * c[0] + c[1] * c[1] - F;
    if (!(rr > 0.0)) return 0;
    *r = sqrt(rr);
    return 1;
}

/* leading a lagging door on to its target: tolerance, rate and how far past the plan */
static const double kFinishTolRad = 0.005, kFinishRateRadS = 0.1, kFinishMaxRad = 0.35;

/* The door's angle from the hand: the turn of (p - c) from the grasp (h0 - c) about -z, c the planner's hinge */
static double door_angle(const vi_door_task_state *s, const double O_p_m[3])
{
    const double ux = s->O_h0_m[0] - s->O_hinge_m[0], uy = s->O_h0_m[1] - s->O_hinge_m[1];
    const double vx = O_p_m[0] - s->O_hinge_m[0], vy = O_p_m[1] - s->O_hinge_m[1];
    return -atan2(ux * vy - uy * vx, ux * vx + uy * vy);
}

/* The planner's circle at theta: handle, and its derivative with respect to theta */
static void planned(const vi_door_task_state *s, const vi_door_task_params *p, double theta, double O_p_m[3],
                    double dp[2])
{
    const double ux = s->O_h0_m[0] - s->O_hinge_m[0], uy = s->O_h0_m[1] - s->O_hinge_m[1];
    const double c = cos(theta), sn = sin(theta);
    O_p_m[0] = s->O_hinge_m[0] + c * ux + sn * uy; /* c + Rz(-theta) (h0 - c) */
    O_p_m[1] = s->O_hinge_m[1] - sn * ux + c * uy;
    O_p_m[2] = p->handle_z_m;
    dp[0] = -sn * ux + c * uy;
    dp[1] = -c * ux - sn * uy;
}

/* Adds the hand's position to the circle fit (one point per mm of path) and moves the planner's hinge
 * towards the fit once the hand has travelled estimate_arc_m from the grasp point. */
static void estimate_hinge(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3])
{
    const double x = O_p_m[0] - s->O_h0_m[0], y = O_p_m[1] - s->O_h0_m[1];
    if (hypot(x - s->fit_last_m[0], y - s->fit_last_m[1]) >= 1e-3) {
        const double z = x * x + y * y, add[9] = {x * x, x * y, y * y, x, y, 1.0, x * z, y * z, z};
        for (int i = 0; i < 9; ++i) s->fit_sum[i] += add[i];
        s->fit_last_m[0] = x;
        s->fit_last_m[1] = y;
        double c[2], r;
        if (sqrt(z) >= p->estimate_arc_m && vi_circle_fit(s->fit_sum, c, &r) &&
            hypot(c[0] + s->O_h0_m[0] - p->hinge_m[0], c[1] + s->O_h0_m[1] - p->hinge_m[1]) <= p->max_hinge_shift_m) {
            s->fit_m[0] = c[0] + s->O_h0_m[0];
            s->fit_m[1] = c[1] + s->O_h0_m[1];
            s->fit_used = 1;
        }
    }
    if (!s->fit_used) return;
    const double a = fmin(1.0, p->dt_s / p->estimate_tau_s); /* first order towards the latest fit, each step */
    s->O_hinge_m[0] += a * (s->fit_m[0] - s->O_hinge_m[0]);
    s->O_hinge_m[1] += a * (s->fit_m[1] - s->O_hinge_m[1]);
}

int vi_door_task_init(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3], const double O_R[9])
{
    if (!(p->radius_m > 0.0) || !(p->open_s > 0.0) || !(p->dt_s > 0.0) || !(p->max_error_m > 0.0) ||
        !(p->still_speed_m_s >= 0.0) || !(p->reach_m > 0.0) || !(p->settle_s >= 0.0) || !(p->grasp_s >= 0.0) ||
        !(p->release_s >= 0.0) || !(p->approach_speed_m_s > 0.0) || !isfinite(p->target_rad) ||
        !vi_all_finite(p->hinge_m, 2) || !isfinite(p->handle_z_m) || !vi_all_finite(O_p_m, 3) ||
        !vi_all_finite(O_R, 9) ||
        (p->estimate_hinge &&
         (!(p->estimate_arc_m > 0.0) || !(p->estimate_tau_s > 0.0) || !(p->max_hinge_shift_m > 0.0))))
        return VI_E_ARG;
    memset(s, 0, sizeof *s);
    double h0[3];
    vi_door_handle(p, 0.0, h0);
    memcpy(s->O_h0_m, h0, sizeof s->O_h0_m);
    memcpy(s->O_hinge_m, p->hinge_m, sizeof s->O_hinge_m);
    s->phase = VI_DOOR_APPROACH;
    memcpy(s->O_R0, O_R, sizeof s->O_R0);
    memcpy(s->O_p_target_m, O_p_m, sizeof s->O_p_target_m);
    return VI_OK;
}

/* R_d = Rz(-theta) R0 */
static void turn(const double R0[9], double theta, double R[9])
{
    const double c = cos(theta), sn = -sin(theta);
    for (int j = 0; j < 3; ++j) {
        R[j] = c * R0[j] - sn * R0[3 + j];
        R[3 + j] = sn * R0[j] + c * R0[3 + j];
        R[6 + j] = R0[6 + j];
    }
}

static void enter(vi_door_task_state *s, vi_door_phase phase)
{
    s->phase = phase;
    s->phase_s = 0.0;
}

/* The desired pose, twist and its rate: the approach's target, or the plan at theta_d moving at theta' and theta''.
 * v_d = d p_d / d theta * theta', w_d = -theta' z; a_d = d2 p_d / d theta2 * theta'^2 + d p_d / d theta * theta'' with
 * d2 p_d / d theta2 = -(p_d - hinge) on the circle, alpha_d = -theta'' z. */
static void desired(const vi_door_task_state *s, const vi_door_task_params *p, double dtheta, double ddtheta,
                    vi_door_task_output *out)
{
    if (s->phase == VI_DOOR_APPROACH) {
        memcpy(out->O_p_d_m, s->O_p_target_m, sizeof out->O_p_d_m);
        memcpy(out->O_R_d, s->O_R0, sizeof out->O_R_d);
        return;
    }
    double dp[2];
    planned(s, p, s->theta_d_rad, out->O_p_d_m, dp);
    turn(s->O_R0, s->theta_d_rad, out->O_R_d);
    out->O_v_d[0] = dp[0] * dtheta;
    out->O_v_d[1] = dp[1] * dtheta;
    out->O_v_d[5] = -dtheta;
    for (int i = 0; i < 2; ++i)
        out->O_a_d[i] = -(out->O_p_d_m[i] - s->O_hinge_m[i]) * dtheta * dtheta + dp[i] * ddtheta;
    out->O_a_d[5] = -ddtheta;
}

void vi_door_task_step(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3],
                       const double O_v_m_s[3], vi_door_task_output *out)
{
    const double dt = p->dt_s;
    double handle0[3];
    vi_door_handle(p, 0.0, handle0);
    memset(out, 0, sizeof *out);
    const double speed = norm3(O_v_m_s);
    out->gmr_frozen = speed < p->still_speed_m_s;
    s->phase_s += dt;
    double dtheta = 0.0, ddtheta = 0.0; /* planned angular rate and acceleration this step */
    switch (s->phase) {
    case VI_DOOR_APPROACH: { /* the target slides to the handle; done when the hand is there and still */
        double d[3], dist;
        for (int i = 0; i < 3; ++i) d[i] = handle0[i] - s->O_p_target_m[i];
        dist = norm3(d);
        const double stepm = p->approach_speed_m_s * dt;
        for (int i = 0; i < 3; ++i)
            s->O_p_target_m[i] = dist <= stepm ? handle0[i] : s->O_p_target_m[i] + d[i] * stepm / dist;
        double e[3];
        for (int i = 0; i < 3; ++i) e[i] = O_p_m[i] - handle0[i];
        s->settle_s = (dist <= stepm && norm3(e) < p->reach_m && speed < p->still_speed_m_s) ? s->settle_s + dt : 0.0;
        if (s->settle_s >= p->settle_s) enter(s, VI_DOOR_GRASP);
        break;
    }
    case VI_DOOR_GRASP:
        if (s->phase_s >= p->grasp_s) {
            enter(s, VI_DOOR_OPEN);
            s->settle_s = 0.0;
            if (p->estimate_hinge) { /* the fit is made about the grasp point, where the hand holds the handle */
                s->O_h0_m[0] = O_p_m[0];
                s->O_h0_m[1] = O_p_m[1];
            }
        }
        break;
    case VI_DOOR_OPEN: {
        double pd[3], e[3], dp[2];
        if (p->estimate_hinge) estimate_hinge(s, p, O_p_m);
        planned(s, p, s->theta_d_rad, pd, dp);
        for (int i = 0; i < 3; ++i) e[i] = O_p_m[i] - pd[i];
        out->planner_paused = norm3(e) > p->max_error_m;
        if (!out->planner_paused && s->tau_s < p->open_s) {
            s->tau_s = fmin(s->tau_s + dt, p->open_s);
            const double u = s->tau_s / p->open_s;
            const double theta = p->target_rad * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            dtheta = (theta - s->theta_d_rad) / dt;
            ddtheta = p->target_rad * u * (60.0 - 180.0 * u + 120.0 * u * u) / (p->open_s * p->open_s);
            s->theta_d_rad = theta;
        }
        /* with the hinge known, the door's own angle is measured: a door that lags its plan (a closing spring
         * or friction against the hand's finite stiffness) is led on past the plan, slowly, until it reaches
         * the target (at most finish_max_rad further) */
        if (p->estimate_hinge && s->fit_used && s->tau_s >= p->open_s && !out->planner_paused &&
            door_angle(s, O_p_m) < p->target_rad - kFinishTolRad && s->theta_d_rad < p->target_rad + kFinishMaxRad) {
            dtheta = kFinishRateRadS;
            s->theta_d_rad += dtheta * dt;
        }
        /* done planning and the hand has come to rest (within the 5 cm rule: the real door may sit off the
         * nominal arc, so the error need not vanish) */
        s->settle_s = (s->tau_s >= p->open_s && !out->planner_paused && dtheta == 0.0 && speed < p->still_speed_m_s)
                          ? s->settle_s + dt
                          : 0.0;
        if (s->settle_s >= p->settle_s) enter(s, VI_DOOR_RELEASE);
        break;
    }
    case VI_DOOR_RELEASE:
        if (s->phase_s >= p->release_s) enter(s, VI_DOOR_DONE);
        break;
    case VI_DOOR_DONE: break;
    }
    desired(s, p, dtheta, ddtheta, out);
    out->theta_d_rad = s->theta_d_rad;
}
