#include "plant_node.h"

#include <math.h>
#include <string.h>

#include "common/vi_error.h"

enum { STATUS_EVERY = 10 }; /* PlantStatus every this many steps */

static int positive(double x) { return isfinite(x) && x > 0.0; }

int vi_plant_node_init(vi_plant_node *n, const vi_plant_node_params *p)
{
    if (!positive(p->lockstep_wait_s) || !positive(p->startup_wait_s) || !positive(p->repeat_s) ||
        !positive(p->guard.dt_s) || p->guard.watchdog_steps < 1 || !(isfinite(p->pace) && p->pace >= 0.0))
        return 1;
    memset(n, 0, sizeof *n);
    n->p = *p;
    vi_plant_guard_init(&n->guard);
    vi_frame_rx_init(&n->rx, 16, 8);
    n->last_command_step = -1;
    n->over = 1;
    return 0;
}

void vi_plant_node_start(vi_plant_node *n, double t0_s) { n->next_tick_s = t0_s; }

vi_plant_wait vi_plant_node_next_kind(const vi_plant_node *n)
{
    if (!n->p.lockstep) return VI_PLANT_WAIT_TICK;
    if (!n->guard.started)
        return VI_PLANT_WAIT_START; /* before braked: an E-stop before the start still waits for one */
    return n->guard.braking ? VI_PLANT_WAIT_BRAKED : VI_PLANT_WAIT_COMMAND;
}

vi_plant_wait vi_plant_node_begin(vi_plant_node *n, long k, double now_s)
{
    n->k = k;
    n->kind = vi_plant_node_next_kind(n);
    n->over = 0;
    switch (n->kind) {
    case VI_PLANT_WAIT_TICK: n->until_s = (n->next_tick_s += n->p.guard.dt_s); break;
    case VI_PLANT_WAIT_START: n->until_s = now_s + n->p.startup_wait_s; break;
    /* braked: no longer than a 1 kHz clock, so a controller slower than the plant finds a state it can answer */
    case VI_PLANT_WAIT_BRAKED: n->until_s = now_s + n->p.guard.dt_s; break;
    case VI_PLANT_WAIT_COMMAND: n->until_s = NAN; break;
    }
    n->next_repeat_s = now_s + n->p.repeat_s;
    return n->kind;
}

long long vi_plant_node_slice_us(const vi_plant_node *n, double now_s)
{
    if (n->kind == VI_PLANT_WAIT_COMMAND) return llround(n->p.lockstep_wait_s * 1e6);
    double left_s = n->until_s - now_s;
    if (n->kind == VI_PLANT_WAIT_START) left_s = fmin(left_s, n->next_repeat_s - now_s);
    return left_s > 0.0 ? (long long)(left_s * 1e6) : 0;
}

vi_plant_command vi_plant_node_on_command(vi_plant_node *n, double state_step, const double *tau_Nm, int cmd_on)
{
    if (n->p.lockstep && lround(state_step) != n->k) return VI_PLANT_COMMAND_STALE;
    const int accepted = vi_plant_guard_command(&n->guard, &n->p.guard, n->k, tau_Nm, cmd_on);
    if (n->p.lockstep) n->over = 1; /* accepted, or refused: then the watchdog counts the step */
    return accepted ? VI_PLANT_COMMAND_ACCEPTED : VI_PLANT_COMMAND_REFUSED;
}

void vi_plant_node_on_estop(vi_plant_node *n, int active) { vi_plant_guard_estop(&n->guard, n->k, active); }

vi_plant_frame vi_plant_node_on_frame(vi_plant_node *n, const vi_can_frame *frame, vi_ft_wrench_msg *ft)
{
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    if (vi_frame_accept(&n->rx, frame, &m, v) != VI_OK) return VI_PLANT_FRAME_OTHER;
    if (m == &vi_dbc_messages[VI_MSG_FT_WRENCH]) {
        vi_ft_wrench_read(v, ft);
        return VI_PLANT_FRAME_HUMAN;
    }
    if (m == &vi_dbc_messages[VI_MSG_EMERGENCY_STOP]) {
        vi_emergency_stop_msg es;
        vi_emergency_stop_read(v, &es);
        vi_plant_node_on_estop(n, es.Active >= 0.5);
        return VI_PLANT_FRAME_ESTOP;
    }
    if (m != &vi_dbc_messages[VI_MSG_TORQUE_COMMAND]) return VI_PLANT_FRAME_OTHER;
    vi_torque_command_msg tc;
    vi_torque_command_read(v, &tc);
    n->last_command = vi_plant_node_on_command(n, tc.StateStep, tc.Tau, tc.CmdMode >= 0.5);
    if (n->last_command == VI_PLANT_COMMAND_ACCEPTED) n->last_command_step = n->k;
    return VI_PLANT_FRAME_COMMAND;
}

int vi_plant_node_on_silence(vi_plant_node *n, double now_s)
{
    int what = VI_PLANT_GO_ON;
    if (n->kind == VI_PLANT_WAIT_COMMAND) {
        n->over = 1;
        return VI_PLANT_WAIT_OVER;
    }
    if (n->kind == VI_PLANT_WAIT_START && now_s >= n->next_repeat_s) {
        n->next_repeat_s += n->p.repeat_s;
        what |= VI_PLANT_REPEAT_STATE;
    }
    if (now_s >= n->until_s) n->over = 1;
    return what | (n->over ? VI_PLANT_WAIT_OVER : 0);
}

double vi_plant_node_not_before_s(const vi_plant_node *n, long k)
{
    if (!n->p.lockstep || !(n->p.pace > 0.0) || k < 1) return -INFINITY;
    return n->pace_t0_s + (double)k * n->p.guard.dt_s / n->p.pace;
}

int vi_plant_node_end(vi_plant_node *n, double now_s)
{
    n->over = 1;
    if (n->p.lockstep && !n->guard.started) return 0;
    if (n->k == 0) n->pace_t0_s = now_s - n->p.guard.dt_s / (n->p.pace > 0.0 ? n->p.pace : 1.0); /* step 1 at once */
    vi_plant_guard_tick(&n->guard, &n->p.guard, n->k);
    return 1;
}

unsigned vi_plant_node_mode_bits(const vi_plant_node *n, int gravity_compensated)
{
    return (n->guard.braking ? VI_JOINT_STATE_PLANT_MODE_BRAKED : 0u) |
           (gravity_compensated ? VI_JOINT_STATE_PLANT_MODE_GRAVITY_COMPENSATED : 0u) |
           (n->p.lockstep ? VI_JOINT_STATE_PLANT_MODE_LOCKSTEP : 0u);
}

int vi_plant_node_status_due(long k) { return k % STATUS_EVERY == 0; }

void vi_plant_node_status(const vi_plant_node *n, long k, vi_plant_status_msg *ps)
{
    memset(ps, 0, sizeof *ps);
    ps->State = n->guard.braking ? VI_PLANT_STATUS_STATE_BRAKING : VI_PLANT_STATUS_STATE_RUNNING;
    ps->Faults = n->guard.faults;
    ps->Step = (double)k;
    ps->CmdAge = fmin(65535.0, (double)(k - n->guard.last_valid) * n->p.guard.dt_s * 1e3);
}
