#include "plant_guard.h"

#include <math.h>
#include <string.h>

#include "protocol/varimp_frames.h"

void vi_plant_guard_init(vi_plant_guard_state *s)
{
    memset(s, 0, sizeof *s);
    s->brake_step = -1;
}

static void brake(vi_plant_guard_state *s, long k)
{
    if (!s->braking && s->brake_step < 0) s->brake_step = k;
    s->braking = 1;
}

int vi_plant_guard_command(vi_plant_guard_state *s, const vi_plant_guard_params *p, long k, const double *tau_Nm,
                           int cmd_on)
{
    /* the rate against the last accepted command, over the steps since it (a real-time command lost on the
     * way leaves a longer interval); 2e-4 Nm: two steps of the DBC's 1e-4 Nm quantisation */
    const long steps = s->started ? (k - s->last_valid > 1 ? k - s->last_valid : 1) : 1;
    const double max_step_Nm = p->rate_max_Nm_s * p->dt_s * (double)steps + 2e-4;
    int within = 1, smooth = 1;
    for (int i = 0; i < p->dof; ++i) {
        within = within && fabs(tau_Nm[i]) <= p->tau_max_Nm[i];
        smooth = smooth && fabs(tau_Nm[i] - s->tau_cmd_Nm[i]) <= max_step_Nm;
    }
    if (!within || !smooth) {
        s->faults |= within ? VI_PLANT_FAULT_TORQUE_RATE : VI_PLANT_FAULT_TORQUE_LIMIT;
        s->refused++;
        return 0;
    }
    for (int i = 0; i < p->dof; ++i) s->tau_cmd_Nm[i] = cmd_on ? tau_Nm[i] : 0.0;
    s->started = 1;
    s->commands++;
    s->last_valid = k;
    return 1;
}

void vi_plant_guard_estop(vi_plant_guard_state *s, long k, int active)
{
    if (active) {
        s->faults |= VI_PLANT_FAULT_ESTOP;
        brake(s, k);
    } else if (s->braking) {
        s->braking = 0;
        s->faults = 0;
        s->resets++;
        s->last_valid = k;
    }
}

void vi_plant_guard_tick(vi_plant_guard_state *s, const vi_plant_guard_params *p, long k)
{
    if (!s->started) {
        s->last_valid = k; /* held until the first command: the watchdog has not started */
        return;
    }
    if (!s->braking && k - s->last_valid >= p->watchdog_steps) {
        s->faults |= VI_PLANT_FAULT_WATCHDOG;
        brake(s, k);
    }
}

int vi_plant_guard_held(const vi_plant_guard_state *s) { return s->braking || !s->started; }

void vi_plant_guard_torque(const vi_plant_guard_state *s, const vi_plant_guard_params *p, double *tau_Nm)
{
    for (int i = 0; i < p->dof; ++i)
        tau_Nm[i] = vi_plant_guard_held(s) ? 0.0 : fmin(fmax(s->tau_cmd_Nm[i], -p->tau_max_Nm[i]), p->tau_max_Nm[i]);
}
