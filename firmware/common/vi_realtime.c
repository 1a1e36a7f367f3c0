#define _GNU_SOURCE
#include "common/vi_realtime.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

double vi_monotonic_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int vi_realtime_enter(const char *prog, long prio)
{
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = (int)prio;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0 || sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
        fprintf(stderr, "%s: --rt %ld: %s (needs root or CAP_SYS_NICE and CAP_IPC_LOCK)\n", prog, prio, strerror(errno));
        return -1;
    }
    return 0;
}
