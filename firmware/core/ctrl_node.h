/* The controller's half of the bus protocol as one pure step per event (the shape of the supervisor and the
 * plant guard): what a JointState is answered with, when the heartbeat goes out, the lock-step rules and the
 * dead-man, around the supervisor (every latch), the plausibility check (once) and the mode's step. No clock,
 * no I/O: the program reads a frame (and the wall clock when vi_ctrl_node_times says so), hands it here, and
 * writes what comes back: read -> node -> write.
 *
 *   event                      rule
 *   JointState, lock-step,     the same command again (the plant repeats its first state until a
 *     the Step answered last     controller answers): the mode does not step, no heartbeat, no telemetry
 *   JointState                 the supervisor's verdict (missed cycle, answer, safe answer); the mode's
 *                                step on the state (the safe answer: on the last usable state, the fault
 *                                latched, so it ramps to zero); the mode is set up at the first usable state
 *   FtWrench, lock-step,       not heard before step 1's state: whether step 0's wrench is heard depends on
 *     before step 1             when the controller started, and a run must not (test_determinism)
 *   FtWrench                   the human's force; zero once the latest is older than wrench_timeout_ms
 *   heartbeat (CtrlStatus)     with every 10th answered step in lock-step; every 10 ms in real time (also
 *                                while the plant is silent); at once with a safe answer
 *   no frame                   real time: staleness (the supervisor), the heartbeat; the idle exit
 * The clock of the supervisor, the dead-man and telemetry's utime_us: in lock-step the plant's steps
 * (VI_CTRL_STEP_S each; a wrench that came after state k is from step k), since the plant stands still while a
 * held-up controller catches up; in real time the wall clock of the frame. */
#ifndef VI_CTRL_NODE_H
#define VI_CTRL_NODE_H

#include <stdint.h>

#include "core/supervisor.h"
#include "common/vi_loop_stats.h"
#include "robot/panda_declared.h"
#include "protocol/frame_codec.h"
#include "protocol/varimp_frames.h"
#include "varimp_telemetry_t.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_CTRL_DOF = VI_PANDA_DOF, VI_CTRL_STATUS_EVERY = 10 };
#define VI_CTRL_STEP_S VI_CONTROL_PERIOD_S /* one plant step: the lock-step clock's tick [s] */
#define VI_CTRL_STATUS_PERIOD_S 10e-3      /* the real-time heartbeat's period [s] */

/* The mode behind the node (ctrl_modes: door, hold, guided, damping). */
typedef struct vi_ctrl_mode {
    void *self;
    /* Everything that depends on the start posture, at the first usable state: 0, or non-zero when the mode
     * cannot start (the program says why). */
    int (*init)(void *self, const double q_rad[VI_CTRL_DOF]);
    /* One step of the mode's law: the torques and its telemetry (gains, errors, fault and status bits). */
    void (*step)(void *self, const double q_rad[VI_CTRL_DOF], const double dq_rad_s[VI_CTRL_DOF],
                 const double O_f_h_N[3], uint32_t faults, double tau_Nm[VI_CTRL_DOF], varimp_telemetry_t *tm);
} vi_ctrl_mode;

typedef struct vi_ctrl_node_params {
    vi_supervisor_params sup; /* its lockstep flag is the node's */
    int status_mode;          /* CtrlStatus.Mode */
    int door;                 /* 1: CtrlStatus.State is the door phase + 1, else NONE */
    double idle_exit_s;       /* stop when no frame came for this long after the first state; <= 0 never [s] */
    int arm;                  /* VI_ARM_*: whose limits the plausibility check of a state applies */
} vi_ctrl_node_params;

typedef enum {
    VI_CTRL_NONE = 0,    /* a missed cycle: nothing to send */
    VI_CTRL_REPEAT = 1,  /* send the last command (node.tc) again, nothing else */
    VI_CTRL_COMMAND = 2, /* send node.tc (and CtrlStatus when vi_ctrl_node_status_due), then vi_ctrl_node_sent */
    VI_CTRL_FAILED = 3   /* the mode could not start: stop */
} vi_ctrl_answer;

/* What a wait without a frame asks for (bits): send CtrlStatus, then stop. */
enum { VI_CTRL_IDLE_STATUS = 1, VI_CTRL_IDLE_EXIT = 2 };

typedef struct vi_ctrl_node {
    vi_ctrl_node_params p;
    vi_ctrl_mode mode;
    vi_supervisor_state sup;
    int ready;                      /* the mode is set up */
    int safe;                       /* the pending answer is the safe one */
    double O_f_h_N[3];              /* the human's force, as the latest FtWrench said [N] */
    double last_q_rad[VI_CTRL_DOF]; /* the last usable state */
    double last_dq_rad_s[VI_CTRL_DOF];
    double last_step;           /* Step of the last answered state; -1 none */
    double t_s;                 /* the pending answer's clock [s] */
    double last_status_s;       /* wall time of the last CtrlStatus (real time) [s] */
    double worst_us, window_us; /* state in to command out: the run's worst, since the last CtrlStatus */
    long answered;              /* distinct states answered */
    int64_t seq;                /* telemetry's sequence number */
    vi_torque_command_msg tc;   /* the latest command */
    varimp_telemetry_t tm;      /* the latest step's telemetry */
    vi_loop_periods periods;    /* real time: the joint states' period as the controller sees it */
    vi_frame_rx rx;             /* the frame guard: length, CRC, counter per message */
} vi_ctrl_node;

void vi_ctrl_node_init(vi_ctrl_node *n, const vi_ctrl_node_params *p, vi_ctrl_mode mode);
/* 1 when the program should read the wall clock as a frame with this CAN id comes: every frame in real time; in
 * lock-step only the state of every 10th answered step, which times its step (a clock read is a system call); with
 * authentication the state's tag, which hands the state over. */
int vi_ctrl_node_times(const vi_ctrl_node *n, uint32_t can_id);
/* A frame from the bus that came at t_in_s (wall clock, NaN when not read), checked by the frame guard (length,
 * CRC, counter) and decoded: an FtWrench is the human's force (vi_ctrl_node_on_wrench), a JointState, refused or
 * not, is answered (vi_ctrl_node_on_state); anything else is VI_CTRL_NONE. */
vi_ctrl_answer vi_ctrl_node_on_frame(vi_ctrl_node *n, const vi_can_frame *frame, double t_in_s);
/* Frames the guard refused so far (unknown id, length, CRC, counter). */
uint64_t vi_ctrl_node_rejected(const vi_ctrl_node *n);
/* An accepted FtWrench that came at t_in_s (wall clock, NaN when not read). */
void vi_ctrl_node_on_wrench(vi_ctrl_node *n, const vi_ft_wrench_msg *ft, double t_in_s);
/* A frame with the JointState id: frame_ok when it passed the frame guard (js then holds it; else js may be
 * NULL), t_in_s its wall clock (NaN when not read). */
vi_ctrl_answer vi_ctrl_node_on_state(vi_ctrl_node *n, int frame_ok, const vi_joint_state_msg *js, double t_in_s);
/* Whether CtrlStatus goes out with the pending command; now_s: the wall clock (unread in lock-step: NaN). */
int vi_ctrl_node_status_due(const vi_ctrl_node *n, double now_s);
/* CtrlStatus from the latest step; its StepTime is the worst step since the last one. */
void vi_ctrl_node_status(vi_ctrl_node *n, double now_s, vi_ctrl_status_msg *cs);
/* The pending command went out step_us after its state came (NaN: not timed). Completes the telemetry (node.tm,
 * to publish now). Returns 1 for the first distinct state answered (the start is no step's cost: a profiler
 * starts there), else 0. */
int vi_ctrl_node_sent(vi_ctrl_node *n, double step_us);
/* A wait ended with no frame; now_s the wall clock (unread in lock-step: NaN). VI_CTRL_IDLE_* bits. */
int vi_ctrl_node_idle(vi_ctrl_node *n, double now_s);

#ifdef __cplusplus
}
#endif
#endif
