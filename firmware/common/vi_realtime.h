/* Real-time setup shared by the 1 kHz processes (--rt PRIO): lock all memory (no page faults in the loop)
 * and run SCHED_FIFO at prio; and their clock. */
#ifndef VI_REALTIME_H
#define VI_REALTIME_H

#ifdef __cplusplus
extern "C" {
#endif

/* CLOCK_MONOTONIC in seconds: the one clock of the 1 kHz processes' loops. */
double vi_monotonic_s(void);
/* Sleeps until CLOCK_MONOTONIC reaches t_s (at once when it has; signals do not cut the sleep short). */
void vi_sleep_until_s(double t_s);

/* 0, or -1 after printing "PROG: --rt PRIO: why" (needs root or CAP_SYS_NICE and CAP_IPC_LOCK). */
int vi_realtime_enter(const char *prog, long prio);

#ifdef __cplusplus
}
#endif
#endif
