#include "core/supervisor.h"

#include <math.h>

#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "protocol/varimp_frames.h"
#include "robot/panda_limits.h"

/* the DBC's value tables name the same bits and codes (cantools decode prints them) */

int vi_supervisor_check(const vi_supervisor_params *p)
{
    if (!(p->stale_ms > 0.0) || !isfinite(p->stale_ms) || !(p->deadline_us > 0.0) || !isfinite(p->deadline_us) ||
        !(p->wrench_timeout_ms > 0.0) || !isfinite(p->wrench_timeout_ms) || p->max_invalid_states < 1 ||
        p->max_deadline_misses < 1)
        return VI_E_ARG;
    return VI_OK;
}

void vi_supervisor_init(vi_supervisor_state *s)
{
    *s = (vi_supervisor_state){.last_state_s = -1.0, .wrench_s = -1.0, .bad_limit = VI_LIMIT_NONE};
}

void vi_supervisor_tick(vi_supervisor_state *s, const vi_supervisor_params *p, double t_s)
{
    if (!p->lockstep && s->last_state_s >= 0.0 && 1e3 * (t_s - s->last_state_s) >= p->stale_ms)
        s->faults |= VI_FAULT_STATE_STALE;
}

vi_sup_action vi_supervisor_on_state(vi_supervisor_state *s, const vi_supervisor_params *p, const vi_sup_state_event *e)
{
    if (!e->frame_ok) { /* a missed cycle; a run of them (libfranka stops after 20) latches */
        if (++s->invalid_run >= p->max_invalid_states) s->faults |= VI_FAULT_STATE_INVALID;
        return VI_SUP_SKIP;
    }
    s->invalid_run = 0;
    vi_supervisor_tick(s, p, e->t_s); /* a state that comes too late is stale all the same */
    s->last_state_s = e->t_s;
    /* the plant braked (its watchdog or an E-stop): what the laws integrated meanwhile is stale */
    if (e->plant_braked) s->faults |= VI_FAULT_PLANT_BRAKED;
    if (e->bad_joint >= 0) { /* like the robot's own reflex: stop at once, and say which joint and why */
        if (!(s->faults & VI_FAULT_STATE_IMPLAUSIBLE)) {
            s->bad_joint = e->bad_joint + 1;
            s->bad_limit = e->limit;
        }
        s->faults |= VI_FAULT_STATE_IMPLAUSIBLE;
        s->implausible++;
        return VI_SUP_SAFE;
    }
    return VI_SUP_ANSWER;
}

void vi_supervisor_step_done(vi_supervisor_state *s, const vi_supervisor_params *p, double step_us)
{
    if (p->lockstep || !(step_us > p->deadline_us)) {
        s->miss_run = 0;
        return;
    }
    s->overruns++;
    if (++s->miss_run >= p->max_deadline_misses) s->faults |= VI_FAULT_DEADLINE;
}

void vi_supervisor_on_wrench(vi_supervisor_state *s, double t_s) { s->wrench_s = t_s; }

int vi_supervisor_wrench_fresh(const vi_supervisor_state *s, const vi_supervisor_params *p, double t_s)
{
    return s->wrench_s >= 0.0 && 1e3 * (t_s - s->wrench_s) <= p->wrench_timeout_ms;
}
