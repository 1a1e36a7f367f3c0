/* The controller's supervisor: every safety latch of varimp_ctrl in one pure step per event, next to its
 * state (the shape of ODrive's watchdog feed/check). The program reports what happened on the bus and the
 * clock; the supervisor answers what to do with a joint state and owns the latched faults (vi_faults.h).
 *
 *   event                         latches                              threshold
 *   JointState-ID frame refused   STATE_INVALID                        the max_invalid_states-th in a row
 *     (length, CRC, counter)      (one refused frame is a missed cycle: no answer)
 *   state the arm cannot be in    STATE_IMPLAUSIBLE, answered safe      the first one (joint and limit kept)
 *   state with PlantMode bit 0    PLANT_BRAKED                         the first one
 *   no state for stale_ms         STATE_STALE (real time only)         t - last state >= stale_ms
 *   step slower than deadline_us  DEADLINE (real time only)            the max_deadline_misses-th in a row
 *   FtWrench                      - (dead-man: the force is zero        t > last wrench + wrench_timeout_ms
 *                                   once it is older)
 * The parameters are the configuration's keys themselves ([controller] stale_ms, deadline_us,
 * max_invalid_states, max_deadline_misses; [guided] wrench_timeout_ms: ctrl_config.cpp binds them here).
 * In lock-step the plant's time stands still while it waits, so wall time neither goes stale nor misses
 * deadlines. Nothing here allocates, reads a clock or does I/O. */
#ifndef VI_SUPERVISOR_H
#define VI_SUPERVISOR_H

#include <stdint.h>

#include "robot/panda_limits.h" /* vi_limit: which check a state failed */

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vi_supervisor_params {
    double stale_ms;          /* no accepted joint state for this long latches STATE_STALE [ms] */
    double deadline_us;       /* state in to command out slower than this is a miss [us] */
    long max_invalid_states;  /* refused JointState frames in a row that latch STATE_INVALID (>= 1) */
    long max_deadline_misses; /* misses in a row that latch DEADLINE (>= 1) */
    double wrench_timeout_ms; /* an FtWrench holds for this long [ms] */
    int lockstep;             /* 1: the plant waits for every answer (no stale, no deadline) */
} vi_supervisor_params;

typedef enum {
    VI_SUP_SKIP = 0,   /* a missed cycle: no answer */
    VI_SUP_ANSWER = 1, /* run the mode's step on this state (it ramps to safe if a fault is latched) */
    VI_SUP_SAFE = 2    /* answer with the safe command: the state cannot be used */
} vi_sup_action;

typedef struct vi_supervisor_state {
    uint32_t faults;      /* latched vi_fault bits */
    long invalid_run;     /* refused JointState frames since the last accepted one */
    long miss_run;        /* deadline misses in a row */
    uint64_t overruns;    /* deadline misses in all */
    uint64_t implausible; /* states the arm cannot be in, in all */
    int bad_joint;        /* 1-7: joint of the first implausible state; 0 none */
    vi_limit bad_limit;   /* the check that state failed */
    double last_state_s;  /* when the last accepted state came; < 0 none yet */
    double wrench_s;      /* when the last FtWrench came; < 0 none */
} vi_supervisor_state;

/* A frame with the JointState ID. frame_ok: it passed the frame guard (length, CRC, counter); then
 * bad_joint (0-based, -1 none) and limit say what the plausibility check found, plant_braked is PlantMode
 * bit 0. t_s: when it came. */
typedef struct vi_sup_state_event {
    double t_s;
    int frame_ok;
    int bad_joint;
    vi_limit limit;
    int plant_braked;
} vi_sup_state_event;

/* VI_OK, or VI_E_ARG for a non-positive time, a zero count or a non-finite value. */
int vi_supervisor_check(const vi_supervisor_params *p);
void vi_supervisor_init(vi_supervisor_state *s);

vi_sup_action vi_supervisor_on_state(vi_supervisor_state *s, const vi_supervisor_params *p,
                                     const vi_sup_state_event *e);
/* No frame came; now is t_s. */
void vi_supervisor_tick(vi_supervisor_state *s, const vi_supervisor_params *p, double t_s);
/* A step took step_us from state in to command out. */
void vi_supervisor_step_done(vi_supervisor_state *s, const vi_supervisor_params *p, double step_us);
/* An FtWrench was accepted at t_s. */
void vi_supervisor_on_wrench(vi_supervisor_state *s, double t_s);
/* 1 when the latest FtWrench still holds at t_s (the dead-man), else 0. */
int vi_supervisor_wrench_fresh(const vi_supervisor_state *s, const vi_supervisor_params *p, double t_s);

#ifdef __cplusplus
}
#endif
#endif
