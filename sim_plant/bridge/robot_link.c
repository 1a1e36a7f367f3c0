#include "robot_link.h"

#include <math.h>
#include <string.h>

#include "common/vi_error.h"
#include "io/auth_key.h"
#include "plant_node.h"

typedef struct robot_link {
    vi_plant_node node;
    double applied_Nm[VI_ROBOT_LINK_DOF];         /* the torque applied last step */
    unsigned robot_faults;                        /* latched ROBOT_ERROR (the node's guard has no such bit) */
    long answered_step;                           /* the last step whose command was accepted in its own wait */
    uint8_t joint_state, plant_status, ft_wrench; /* frame counters */
    vi_frame_auth auth;                           /* --auth-key: the key's context (node.rx.auth points here) */
} robot_link;

unsigned vi_robot_link_robot_error_bit(void) { return VI_PLANT_FAULT_ROBOT_ERROR; }

size_t vi_robot_link_size(void) { return sizeof(robot_link); }

int vi_robot_link_init(void *link, const double tau_max_Nm[VI_ROBOT_LINK_DOF], double rate_max_Nm_s, double dt_s,
                       double watchdog_s, double budget_s, double startup_s, double repeat_s)
{
    robot_link *l = (robot_link *)link;
    vi_plant_node_params p;
    memset(&p, 0, sizeof p);
    p.guard.dof = VI_ROBOT_LINK_DOF;
    for (int i = 0; i < VI_ROBOT_LINK_DOF; ++i) {
        if (!(isfinite(tau_max_Nm[i]) && tau_max_Nm[i] > 0.0)) return 1;
        p.guard.tau_max_Nm[i] = tau_max_Nm[i];
    }
    if (!(isfinite(rate_max_Nm_s) && rate_max_Nm_s > 0.0 && isfinite(watchdog_s) && watchdog_s > 0.0)) return 1;
    p.guard.rate_max_Nm_s = rate_max_Nm_s;
    p.guard.dt_s = dt_s;
    p.guard.watchdog_steps = (long)ceil(watchdog_s / dt_s - 1e-9);
    p.lockstep = 1; /* the command must answer this cycle's state */
    p.lockstep_wait_s = budget_s;
    p.startup_wait_s = startup_s;
    p.repeat_s = repeat_s;
    p.pace = 0.0; /* the arm keeps the time */
    memset(l, 0, sizeof *l);
    l->answered_step = -1;
    return vi_plant_node_init(&l->node, &p);
}

int vi_robot_link_begin(void *link, long k, double now_s)
{
    robot_link *l = (robot_link *)link;
    switch (vi_plant_node_begin(&l->node, k, now_s)) {
    case VI_PLANT_WAIT_START: return 2;
    case VI_PLANT_WAIT_BRAKED: return 3;
    default: return 1;
    }
}

long long vi_robot_link_slice_us(const void *link, double now_s)
{
    return vi_plant_node_slice_us(&((const robot_link *)link)->node, now_s);
}

int vi_robot_link_on_frame(void *link, uint32_t id, int fd, const uint8_t *data, unsigned len, int *over)
{
    robot_link *l = (robot_link *)link;
    *over = l->node.over;
    if (len > VI_CAN_MAX_DATA) return 0; /* no frame of the bus */
    vi_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = (uint8_t)len;
    f.flags = fd ? (uint8_t)VI_CAN_FLAG_FD : (uint8_t)0;
    memcpy(f.data, data, len);
    vi_ft_wrench_msg ft;
    const vi_plant_frame what = vi_plant_node_on_frame(&l->node, &f, &ft);
    if (what == VI_PLANT_FRAME_COMMAND && l->node.last_command == VI_PLANT_COMMAND_ACCEPTED)
        l->answered_step = l->node.k;
    *over = l->node.over;
    switch (what) {
    case VI_PLANT_FRAME_COMMAND: return 1;
    case VI_PLANT_FRAME_ESTOP: return 2;
    case VI_PLANT_FRAME_HUMAN: return 3;
    default: return 0;
    }
}

int vi_robot_link_on_silence(void *link, double now_s)
{
    const int what = vi_plant_node_on_silence(&((robot_link *)link)->node, now_s);
    return ((what & VI_PLANT_REPEAT_STATE) ? 1 : 0) | ((what & VI_PLANT_WAIT_OVER) ? 2 : 0);
}

int vi_robot_link_end(void *link, double now_s) { return vi_plant_node_end(&((robot_link *)link)->node, now_s); }

int vi_robot_link_answered(const void *link, long k) { return ((const robot_link *)link)->answered_step == k; }

int vi_robot_link_torque(void *link, double tau_Nm[VI_ROBOT_LINK_DOF])
{
    robot_link *l = (robot_link *)link;
    const vi_plant_node_params *p = &l->node.p;
    double accepted[VI_PLANT_GUARD_MAX_JOINTS];
    vi_plant_guard_torque(&l->node.guard, &p->guard, accepted);
    const int held = vi_plant_guard_held(&l->node.guard);
    const int fresh = l->answered_step == l->node.k;
    const double step_Nm = p->guard.rate_max_Nm_s * p->guard.dt_s;
    for (int i = 0; i < VI_ROBOT_LINK_DOF; ++i) {
        /* a missed answer (or the brake): from the last applied torque toward zero at the rate limit */
        const double a = l->applied_Nm[i];
        tau_Nm[i] = (fresh && !held) ? accepted[i] : a - fmax(-step_Nm, fmin(step_Nm, a));
        l->applied_Nm[i] = tau_Nm[i];
    }
    return l->node.guard.braking;
}

unsigned vi_robot_link_faults(const void *link)
{
    const robot_link *l = (const robot_link *)link;
    return l->node.guard.faults | l->robot_faults;
}

static int frame_out(int rc, const vi_can_frame *f, uint32_t *id, uint8_t *data, unsigned *len)
{
    if (rc != VI_OK) return rc;
    *id = f->id;
    memcpy(data, f->data, f->len);
    *len = f->len;
    return VI_OK;
}

int vi_robot_link_state_frame(void *link, long k, const double q_rad[VI_ROBOT_LINK_DOF],
                              const double dq_rad_s[VI_ROBOT_LINK_DOF], const double tau_J_Nm[VI_ROBOT_LINK_DOF],
                              uint32_t *id, uint8_t *data, unsigned *len)
{
    robot_link *l = (robot_link *)link;
    vi_joint_state_msg js;
    memset(&js, 0, sizeof js);
    /* the arm keeps the time: not a lock-step plant, though the node waits as one for this cycle's answer */
    js.PlantMode = (double)(vi_plant_node_mode_bits(&l->node, 1) & ~(unsigned)VI_JOINT_STATE_PLANT_MODE_LOCKSTEP);
    for (int i = 0; i < VI_ROBOT_LINK_DOF; ++i) js.Q[i] = q_rad[i], js.Qd[i] = dq_rad_s[i], js.TauJ[i] = tau_J_Nm[i];
    js.Step = (double)k;
    vi_joint_state_clip(&js); /* a state beyond a signal's range is still sent, saturated (the plant's rule) */
    vi_can_frame f;
    return frame_out(vi_joint_state_pack(&js, l->joint_state++, &f), &f, id, data, len);
}

int vi_robot_link_status_frame(void *link, long k, unsigned robot_faults, uint32_t *id, uint8_t *data, unsigned *len)
{
    robot_link *l = (robot_link *)link;
    l->robot_faults |= robot_faults & VI_PLANT_FAULT_ROBOT_ERROR;
    vi_plant_status_msg ps;
    vi_plant_node_status(&l->node, k, &ps);
    ps.Faults = (double)vi_robot_link_faults(l);
    if (l->robot_faults) ps.State = VI_PLANT_STATUS_STATE_FAULT;
    vi_plant_status_clip(&ps); /* a step beyond the signal's range is still sent, saturated */
    vi_can_frame f;
    return frame_out(vi_plant_status_pack(&ps, l->plant_status++, &f), &f, id, data, len);
}

int vi_robot_link_wrench_frame(void *link, const double O_F_ext_N_Nm[6], uint32_t *id, uint8_t *data, unsigned *len)
{
    robot_link *l = (robot_link *)link;
    vi_ft_wrench_msg ft;
    ft.Source = VI_FT_WRENCH_SOURCE_ROBOT_ESTIMATE;
    ft.Fx = O_F_ext_N_Nm[0], ft.Fy = O_F_ext_N_Nm[1], ft.Fz = O_F_ext_N_Nm[2];
    ft.Tx = O_F_ext_N_Nm[3], ft.Ty = O_F_ext_N_Nm[4], ft.Tz = O_F_ext_N_Nm[5];
    vi_ft_wrench_clip(&ft);
    vi_can_frame f;
    return frame_out(vi_ft_wrench_pack(&ft, l->ft_wrench++, &f), &f, id, data, len);
}

int vi_robot_link_auth(void *link, const char *key_path, char *why, size_t size)
{
    robot_link *l = (robot_link *)link;
    if (vi_auth_key_open(&l->auth, key_path, VI_AUTH_OWN_SESSION, why, size) != VI_OK) return 1;
    l->node.rx.auth = &l->auth;
    return 0;
}

int vi_robot_link_tag_frame(void *link, uint32_t id, const uint8_t *data, unsigned len, uint32_t *tag_id, uint8_t *tag,
                            unsigned *tag_len)
{
    robot_link *l = (robot_link *)link;
    if (!l->node.rx.auth || len > VI_CAN_MAX_DATA) return VI_E_ARG;
    vi_can_frame f = {.id = id, .len = (uint8_t)len, .flags = (uint8_t)(VI_CAN_FLAG_FD | VI_CAN_FLAG_BRS)};
    memcpy(f.data, data, len);
    vi_can_frame t;
    return frame_out(vi_frame_auth_tag(&l->auth, &f, &t), &t, tag_id, tag, tag_len);
}

void vi_robot_link_auth_counts(const void *link, uint64_t counts[2])
{
    const robot_link *l = (const robot_link *)link;
    const vi_frame_auth_stats *s = &l->auth.stats;
    counts[0] = l->node.rx.auth ? s->bad_mac + s->stale : 0;
    counts[1] = l->node.rx.auth ? s->unauth_stops : 0;
}
