/* What both programs' loops measure about themselves, as plain arithmetic (the clock is read by the program):
 * the period of a stream of events (the controller's joint states in real time) and a profiler that sums
 * wall time per phase of a step. No allocation, no clock, no I/O. */
#ifndef VI_LOOP_STATS_H
#define VI_LOOP_STATS_H

#ifdef __cplusplus
extern "C" {
#endif

/* Periods of an event stream [s]; one over late_s is late. */
typedef struct vi_loop_periods {
    double sum_s, sum_sq_s2, max_s, late_s;
    long n, late;
} vi_loop_periods;

void vi_loop_periods_init(vi_loop_periods *p, double late_s);
void vi_loop_periods_add(vi_loop_periods *p, double period_s);
/* NaN (null in a summary) before the first period. */
double vi_loop_periods_mean_s(const vi_loop_periods *p);
double vi_loop_periods_std_s(const vi_loop_periods *p);
double vi_loop_periods_max_s(const vi_loop_periods *p);

enum { VI_LOOP_MAX_PHASES = 8 };

/* Wall time per phase of a step: lap(ph, now) closes phase ph at now. */
typedef struct vi_loop_profile {
    int on;                             /* 0: every call is a no-op (the program reads no clock either) */
    double lap_s;                       /* when the open phase began */
    double phase_s[VI_LOOP_MAX_PHASES]; /* summed since the last reset */
} vi_loop_profile;

void vi_loop_profile_init(vi_loop_profile *p, int on, double now_s);
void vi_loop_profile_lap(vi_loop_profile *p, int phase, double now_s);
/* Every phase back to zero, the open one from now (the start of a run is no step's cost). */
void vi_loop_profile_reset(vi_loop_profile *p, double now_s);

#ifdef __cplusplus
}
#endif
#endif
