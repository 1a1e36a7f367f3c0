#include "app/door_task.h"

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

int vi_door_task_init(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3], const double O_R[9])
{
    if (!(p->radius_m > 0.0) || !(p->open_s > 0.0) || !(p->dt_s > 0.0) || !(p->max_error_m > 0.0) ||
        !(p->still_speed_m_s >= 0.0) || !(p->reach_m > 0.0) || !(p->settle_s >= 0.0) || !(p->grasp_s >= 0.0) ||
        !(p->release_s >= 0.0) || !(p->approach_speed_m_s > 0.0) || !isfinite(p->target_rad) ||
        !vi_all_finite(p->hinge_m, 2) || !isfinite(p->handle_z_m) || !vi_all_finite(O_p_m, 3) || !vi_all_finite(O_R, 9))
        return VI_E_ARG;
    memset(s, 0, sizeof *s);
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

void vi_door_task_step(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3], const double O_v_m_s[3],
                       vi_door_task_output *out)
{
    const double dt = p->dt_s;
    double handle0[3];
    vi_door_handle(p, 0.0, handle0);
    memset(out, 0, sizeof *out);
    const double speed = norm3(O_v_m_s);
    out->gmr_frozen = speed < p->still_speed_m_s;
    s->phase_s += dt;
    double dtheta = 0.0;  /* planned angular rate this step */
    switch (s->phase) {
    case VI_DOOR_APPROACH: {  /* the target slides to the handle; done when the hand is there and still */
        double d[3], dist;
        for (int i = 0; i < 3; ++i) d[i] = handle0[i] - s->O_p_target_m[i];
        dist = norm3(d);
        const double stepm = p->approach_speed_m_s * dt;
        for (int i = 0; i < 3; ++i) s->O_p_target_m[i] = dist <= stepm ? handle0[i] : s->O_p_target_m[i] + d[i] * stepm / dist;
        double e[3];
        for (int i = 0; i < 3; ++i) e[i] = O_p_m[i] - handle0[i];
        s->settle_s = (dist <= stepm && norm3(e) < p->reach_m && speed < p->still_speed_m_s) ? s->settle_s + dt : 0.0;
        if (s->settle_s >= p->settle_s) enter(s, VI_DOOR_GRASP);
        break;
    }
    case VI_DOOR_GRASP:
        if (s->phase_s >= p->grasp_s) { enter(s, VI_DOOR_OPEN); s->settle_s = 0.0; }
        break;
    case VI_DOOR_OPEN: {
        double pd[3], e[3];
        vi_door_handle(p, s->theta_d_rad, pd);
        for (int i = 0; i < 3; ++i) e[i] = O_p_m[i] - pd[i];
        out->planner_paused = norm3(e) > p->max_error_m;
        if (!out->planner_paused && s->tau_s < p->open_s) {
            s->tau_s = fmin(s->tau_s + dt, p->open_s);
            const double u = s->tau_s / p->open_s;
            const double theta = p->target_rad * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            dtheta = (theta - s->theta_d_rad) / dt;
            s->theta_d_rad = theta;
        }
        /* done planning and the hand has come to rest (within the 5 cm rule: the real door may sit off the
         * nominal arc, so the error need not vanish) */
        s->settle_s = (s->tau_s >= p->open_s && !out->planner_paused && speed < p->still_speed_m_s) ? s->settle_s + dt : 0.0;
        if (s->settle_s >= p->settle_s) enter(s, VI_DOOR_RELEASE);
        break;
    }
    case VI_DOOR_RELEASE:
        if (s->phase_s >= p->release_s) enter(s, VI_DOOR_DONE);
        break;
    case VI_DOOR_DONE: break;
    }
    if (s->phase == VI_DOOR_APPROACH) {
        memcpy(out->O_p_d_m, s->O_p_target_m, sizeof out->O_p_d_m);
        memcpy(out->O_R_d, s->O_R0, sizeof out->O_R_d);
    } else {
        vi_door_handle(p, s->theta_d_rad, out->O_p_d_m);
        turn(s->O_R0, s->theta_d_rad, out->O_R_d);
        /* v_d = d p_d / d theta * theta', w_d = -theta' z */
        out->O_v_d[0] = -p->radius_m * cos(s->theta_d_rad) * dtheta;
        out->O_v_d[1] = p->radius_m * sin(s->theta_d_rad) * dtheta;
        out->O_v_d[5] = -dtheta;
    }
    out->theta_d_rad = s->theta_d_rad;
}
