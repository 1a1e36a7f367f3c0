#include "common/vi_loop_stats.h"

#include <math.h>
#include <string.h>

void vi_loop_periods_init(vi_loop_periods *p, double late_s)
{
    memset(p, 0, sizeof *p);
    p->late_s = late_s;
}

void vi_loop_periods_add(vi_loop_periods *p, double period_s)
{
    p->sum_s += period_s;
    p->sum_sq_s2 += period_s * period_s;
    p->max_s = period_s > p->max_s ? period_s : p->max_s;
    p->late += period_s > p->late_s;
    p->n++;
}

double vi_loop_periods_mean_s(const vi_loop_periods *p) { return p->n ? p->sum_s / (double)p->n : (double)NAN; }

double vi_loop_periods_max_s(const vi_loop_periods *p) { return p->n ? p->max_s : (double)NAN; }

double vi_loop_periods_std_s(const vi_loop_periods *p)
{
    if (!p->n) return (double)NAN;
    const double mean = vi_loop_periods_mean_s(p);
    const double var = p->sum_sq_s2 / (double)p->n - mean * mean;
    return sqrt(var > 0 ? var : 0.0);
}

void vi_loop_profile_init(vi_loop_profile *p, int on, double now_s)
{
    memset(p, 0, sizeof *p);
    p->on = on;
    p->lap_s = now_s;
}

void vi_loop_profile_lap(vi_loop_profile *p, int phase, double now_s)
{
    if (!p->on || phase < 0 || phase >= VI_LOOP_MAX_PHASES) return;
    p->phase_s[phase] += now_s - p->lap_s;
    p->lap_s = now_s;
}

void vi_loop_profile_reset(vi_loop_profile *p, double now_s)
{
    if (!p->on) return;
    memset(p->phase_s, 0, sizeof p->phase_s);
    p->lap_s = now_s;
}
