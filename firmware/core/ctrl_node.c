#include "core/ctrl_node.h"

#include <math.h>
#include <string.h>

#include "common/vi_error.h"
#include "robot/panda_limits.h"

void vi_ctrl_node_init(vi_ctrl_node *n, const vi_ctrl_node_params *p, vi_ctrl_mode mode)
{
    memset(n, 0, sizeof *n);
    n->p = *p;
    n->mode = mode;
    vi_supervisor_init(&n->sup);
    n->last_step = -1.0;
    n->last_status_s = -1.0;
    vi_loop_periods_init(&n->periods, 1.5 * VI_CTRL_STEP_S);
    vi_frame_rx_init(&n->rx, 16, 8);
}

vi_ctrl_answer vi_ctrl_node_on_frame(vi_ctrl_node *n, const vi_can_frame *frame, double t_in_s)
{
    const vi_dbc_message *m = NULL;
    double v[VI_DBC_MAX_SIGNALS];
    const int verdict = vi_frame_accept(&n->rx, frame, &m, v);
    if (verdict == VI_OK && m == &vi_dbc_messages[VI_MSG_FT_WRENCH]) {
        vi_ft_wrench_msg ft;
        vi_ft_wrench_read(v, &ft);
        vi_ctrl_node_on_wrench(n, &ft, t_in_s);
        return VI_CTRL_NONE;
    }
    /* a state refused by its own checks, or by its tag's (which names it), is answered as a refused state */
    const int state = m == &vi_dbc_messages[VI_MSG_JOINT_STATE] || (frame->id == VI_JOINT_STATE_ID && !m);
    if (verdict == VI_E_PENDING || !state) return VI_CTRL_NONE;
    vi_joint_state_msg js;
    memset(&js, 0, sizeof js);
    if (verdict == VI_OK) vi_joint_state_read(v, &js);
    return vi_ctrl_node_on_state(n, verdict == VI_OK, &js, t_in_s);
}

uint64_t vi_ctrl_node_rejected(const vi_ctrl_node *n) { return vi_frame_rx_refused(&n->rx.stats); }

/* the loop's clock at a frame: the plant's step in lock-step, the frame's wall clock in real time [s] */
static double clock_s(const vi_ctrl_node *n, double wall_s, double step)
{
    return n->p.sup.lockstep ? fmax(step, 0.0) * VI_CTRL_STEP_S : wall_s;
}

int vi_ctrl_node_times(const vi_ctrl_node *n, uint32_t can_id)
{
    /* with authentication the state's tag is what hands the state over (its MAC's check is then in the step) */
    const int state = can_id == VI_JOINT_STATE_ID || (n->rx.auth && can_id == VI_AUTH_TAG_ID);
    return !n->p.sup.lockstep || (state && n->answered % VI_CTRL_STATUS_EVERY == 0);
}

void vi_ctrl_node_on_wrench(vi_ctrl_node *n, const vi_ft_wrench_msg *ft, double t_in_s)
{
    if (n->p.sup.lockstep && n->last_step <= 0.0) return;
    n->O_f_h_N[0] = ft->Fx;
    n->O_f_h_N[1] = ft->Fy;
    n->O_f_h_N[2] = ft->Fz;
    vi_supervisor_on_wrench(&n->sup, clock_s(n, t_in_s, n->last_step));
}

/* the supervisor's event for a JointState frame: the plausibility check once, its limit named */
static vi_sup_state_event state_event(vi_ctrl_node *n, int frame_ok, const vi_joint_state_msg *js, double t_in_s)
{
    vi_sup_state_event e = {clock_s(n, t_in_s, n->last_step), frame_ok, -1, VI_LIMIT_NONE, 0};
    if (!frame_ok) return e;
    int limit = VI_LIMIT_NONE;
    if (vi_arm_state_check(&VI_ARM_LIMITS[n->p.arm], js->Q, js->Qd, &e.bad_joint, &limit) != VI_OK)
        e.limit = (vi_limit)limit;
    e.plant_braked = ((unsigned)js->PlantMode & VI_JOINT_STATE_PLANT_MODE_BRAKED) != 0;
    e.t_s = clock_s(n, t_in_s, js->Step);
    if (!n->p.sup.lockstep && n->sup.last_state_s > 0) vi_loop_periods_add(&n->periods, t_in_s - n->sup.last_state_s);
    return e;
}

vi_ctrl_answer vi_ctrl_node_on_state(vi_ctrl_node *n, int frame_ok, const vi_joint_state_msg *js_in, double t_in_s)
{
    static const vi_joint_state_msg none; /* what a refused frame is answered on: the safe command for step 0 */
    const vi_joint_state_msg *js = frame_ok && js_in ? js_in : &none;
    const vi_sup_state_event e = state_event(n, frame_ok && js_in, js, t_in_s);
    const vi_sup_action action = vi_supervisor_on_state(&n->sup, &n->p.sup, &e);
    if (action == VI_SUP_SKIP) return VI_CTRL_NONE;
    /* a state the plant repeated while waiting for its first answer: the same command, the mode steps once a step */
    if (n->p.sup.lockstep && action == VI_SUP_ANSWER && js->Step == n->last_step && n->ready) return VI_CTRL_REPEAT;
    if (action == VI_SUP_ANSWER) {
        memcpy(n->last_q_rad, js->Q, sizeof n->last_q_rad);
        memcpy(n->last_dq_rad_s, js->Qd, sizeof n->last_dq_rad_s);
        if (!n->ready) {
            if (n->mode.init(n->mode.self, js->Q) != 0) return VI_CTRL_FAILED;
            n->ready = 1;
        }
    }
    n->safe = action == VI_SUP_SAFE;
    n->t_s = clock_s(n, t_in_s, js->Step);
    if (!vi_supervisor_wrench_fresh(&n->sup, &n->p.sup, n->t_s))
        n->O_f_h_N[0] = n->O_f_h_N[1] = n->O_f_h_N[2] = 0.0; /* dead-man */
    memset(&n->tm, 0, sizeof n->tm);
    memset(&n->tc, 0, sizeof n->tc);
    /* the safe answer: the mode's step on the last usable state with the fault latched (it ramps to zero) */
    if (n->ready)
        n->mode.step(n->mode.self, n->last_q_rad, n->last_dq_rad_s, n->O_f_h_N, n->sup.faults, n->tc.Tau, &n->tm);
    memcpy(n->tm.q_rad, js->Q, sizeof n->tm.q_rad); /* telemetry shows the state as it came */
    memcpy(n->tm.dq_rad_s, js->Qd, sizeof n->tm.dq_rad_s);
    n->tm.fault_bits |= (int32_t)n->sup.faults;
    n->tm.bad_joint = (int8_t)n->sup.bad_joint;
    n->tm.bad_limit = (int8_t)n->sup.bad_limit;
    n->tm.plant_step = (int64_t)js->Step;
    n->tc.StateStep = js->Step;
    n->tc.CmdMode = VI_TORQUE_COMMAND_CMD_MODE_TORQUE_OVER_GRAVITY;
    return VI_CTRL_COMMAND;
}

int vi_ctrl_node_status_due(const vi_ctrl_node *n, double now_s)
{
    if (n->safe) return 1;
    return n->p.sup.lockstep ? n->answered % VI_CTRL_STATUS_EVERY == 0
                             : now_s - n->last_status_s >= VI_CTRL_STATUS_PERIOD_S;
}

void vi_ctrl_node_status(vi_ctrl_node *n, double now_s, vi_ctrl_status_msg *cs)
{
    memset(cs, 0, sizeof *cs);
    cs->State = n->p.door ? n->tm.state + 1 : VI_CTRL_STATUS_STATE_NONE;
    cs->Mode = n->p.status_mode;
    cs->Faults = (double)((uint32_t)n->tm.fault_bits | n->sup.faults);
    cs->Status = n->tm.status_bits;
    cs->BadJoint = n->sup.bad_joint;
    cs->BadLimit = n->sup.bad_limit;
    cs->Overruns = n->sup.overruns > 65535 ? 65535.0 : (double)n->sup.overruns;
    cs->TankEnergy = n->tm.tank_energy_J < 65.535 ? n->tm.tank_energy_J : 65.535;
    cs->StepTime = n->window_us < 65535 ? n->window_us : 65535;
    n->window_us = 0.0;
    n->last_status_s = now_s;
}

int vi_ctrl_node_sent(vi_ctrl_node *n, double step_us)
{
    n->worst_us = step_us > n->worst_us ? step_us : n->worst_us; /* NaN (not timed) changes neither */
    n->window_us = step_us > n->window_us ? step_us : n->window_us;
    vi_supervisor_step_done(&n->sup, &n->p.sup, step_us);
    n->tm.utime_us = llround(1e6 * n->t_s);
    n->tm.seq = n->seq++;
    n->tm.step_time_us = (float)step_us;
    n->tm.overruns = (int32_t)n->sup.overruns;
    n->tm.can_rx_rejects = (int32_t)vi_ctrl_node_rejected(n);
    const int first = (double)n->tm.plant_step != n->last_step && ++n->answered == 1;
    n->last_step = (double)n->tm.plant_step;
    return first;
}

int vi_ctrl_node_idle(vi_ctrl_node *n, double now_s)
{
    /* lock-step: no staleness or heartbeat while the plant's time stands still; a whole wait without a frame after
     * a state is the idle exit (the program's wait lasts idle_exit_s) */
    if (n->p.sup.lockstep) return n->p.idle_exit_s > 0 && n->sup.last_state_s >= 0.0 ? VI_CTRL_IDLE_EXIT : 0;
    vi_supervisor_tick(&n->sup, &n->p.sup, now_s);
    const int status = n->ready && now_s - n->last_status_s >= VI_CTRL_STATUS_PERIOD_S ? VI_CTRL_IDLE_STATUS : 0;
    const int stop = n->p.idle_exit_s > 0 && n->sup.last_state_s > 0 && now_s - n->sup.last_state_s > n->p.idle_exit_s;
    return status | (stop ? VI_CTRL_IDLE_EXIT : 0);
}
