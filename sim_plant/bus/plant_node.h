/* The plant's half of the lock-step protocol, as one pure step per event around the plant guard: how long
 * step k waits for commands, which command counts, when the wait ends and what the end of a wait means for
 * the watchdog. Times come in as arguments (the program reads the clock); no I/O.
 *
 *   wait kind (vi_plant_node_begin)     lasts                          ends early on
 *   TICK     real time                  to the next 1 kHz tick          never (the latest command is applied)
 *   COMMAND  lock-step, running         lockstep_wait_s, a budget the   the command for k, accepted or refused
 *                                         link keeps (no clock read)      (a refused one: the watchdog counts it)
 *   START    lock-step, no command yet  startup_wait_s; the first state the first command (accepted: the run
 *                                         repeated every repeat_s         starts; refused or none: no controller)
 *   BRAKED   lock-step, braked          one step's dt_s of wall time    the command for k, accepted or refused
 *
 * A TorqueCommand whose StateStep is not k is stale in lock-step (ignored); in real time every command is
 * for the current step. The wait's end is the watchdog's tick.
 *
 * Paced lock-step (pace > 0): step k does not begin before t0 + k dt / pace of wall time, so a human who pushes
 * in real time (a python-can script, an LCM tool) acts on the arm for as long as the push lasts, and the
 * handshake stays the lock-step's (a step that comes late only delays the next ones; it skips none). */
#ifndef VI_PLANT_NODE_H
#define VI_PLANT_NODE_H

#include "plant_guard.h"
#include "protocol/frame_codec.h"
#include "protocol/varimp_frames.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vi_plant_node_params {
    vi_plant_guard_params guard;
    int lockstep;           /* 1: every step waits for the command that answers its state */
    double lockstep_wait_s; /* lock-step, running: wall time one step waits for its command [s] */
    double startup_wait_s;  /* lock-step: wall time for a controller to answer the first state [s] */
    double repeat_s;        /* lock-step, before the first command: the first state is sent again this often [s] */
    double pace;            /* lock-step: simulated over wall time, at most (1: real time; 0: as fast as it goes) */
} vi_plant_node_params;

typedef enum vi_plant_wait {
    VI_PLANT_WAIT_TICK,
    VI_PLANT_WAIT_COMMAND,
    VI_PLANT_WAIT_START,
    VI_PLANT_WAIT_BRAKED
} vi_plant_wait;

typedef enum vi_plant_command {
    VI_PLANT_COMMAND_STALE,    /* lock-step: answers another state; ignored */
    VI_PLANT_COMMAND_ACCEPTED, /* the guard took it */
    VI_PLANT_COMMAND_REFUSED   /* beyond the torque or rate limit: the guard latched a fault */
} vi_plant_command;

/* What a frame was (vi_plant_node_on_frame). */
typedef enum vi_plant_frame {
    VI_PLANT_FRAME_OTHER,   /* refused by the frame guard, or of no concern to the plant */
    VI_PLANT_FRAME_COMMAND, /* a TorqueCommand: n->last_command says what became of it */
    VI_PLANT_FRAME_ESTOP,   /* an EmergencyStop, applied */
    VI_PLANT_FRAME_HUMAN    /* an FtWrench: the program applies it when the scene's human comes from CAN */
} vi_plant_frame;

/* What the end of a silent stretch of the wait means (vi_plant_node_on_silence). */
enum { VI_PLANT_GO_ON = 0, VI_PLANT_REPEAT_STATE = 1, VI_PLANT_WAIT_OVER = 2 };

typedef struct vi_plant_node {
    vi_plant_node_params p;
    vi_plant_guard_state guard;
    long k; /* the step that waits */
    vi_plant_wait kind;
    int over; /* 1: this step's wait has ended */
    double until_s, next_repeat_s, next_tick_s;
    double pace_t0_s;              /* paced: wall time of step 1's begin, less one step's pace */
    vi_plant_command last_command; /* what became of the latest TorqueCommand */
    long last_command_step;        /* the step of the last accepted command (-1: none) */
    vi_frame_rx rx;                /* the frame guard: length, CRC, counter per message */
} vi_plant_node;

/* Non-zero if a parameter is out of range (times not positive and finite, no watchdog step). */
int vi_plant_node_init(vi_plant_node *n, const vi_plant_node_params *p);
/* The run starts at t0_s: real time's first tick. */
void vi_plant_node_start(vi_plant_node *n, double t0_s);
/* Step k's wait begins at now_s (unread, NaN, for COMMAND: its budget needs no clock). */
vi_plant_wait vi_plant_node_begin(vi_plant_node *n, long k, double now_s);
/* Paced lock-step: the wall time before which step k may not begin [s] (-inf when not paced). The clock of
 * the pace starts at the first answered state (the controller's start is no step's time). */
double vi_plant_node_not_before_s(const vi_plant_node *n, long k);
/* The kind step k's wait will be (it needs the clock unless COMMAND). */
vi_plant_wait vi_plant_node_next_kind(const vi_plant_node *n);
/* COMMAND: the budget for the link [us]; else how long the next silent stretch may last [us], >= 0. */
long long vi_plant_node_slice_us(const vi_plant_node *n, double now_s);
/* A TorqueCommand (StateStep, torques, CmdMode >= 0.5) during step k's wait. */
vi_plant_command vi_plant_node_on_command(vi_plant_node *n, double state_step, const double *tau_Nm, int cmd_on);
/* A frame from the bus during step k's wait, checked by the frame guard and decoded; an FtWrench into *ft. */
vi_plant_frame vi_plant_node_on_frame(vi_plant_node *n, const vi_can_frame *frame, vi_ft_wrench_msg *ft);
/* An EmergencyStop frame. */
void vi_plant_node_on_estop(vi_plant_node *n, int active);
/* A silent stretch ended at now_s (COMMAND: the link's budget ran out; now_s unread): VI_PLANT_* bits. */
int vi_plant_node_on_silence(vi_plant_node *n, double now_s);
/* The wait is over at now_s (the program stops waiting too when it is told to quit): the watchdog's tick. 0 when
 * a lock-step start found no controller (no command accepted). */
int vi_plant_node_end(vi_plant_node *n, double now_s);
/* JointState.PlantMode bits (gravity-compensated is the scene's). */
unsigned vi_plant_node_mode_bits(const vi_plant_node *n, int gravity_compensated);
/* PlantStatus is due at step k: every 10 steps, from step 0. */
int vi_plant_node_status_due(long k);
/* PlantStatus at step k: the guard's state and faults, the age of the last accepted command. */
void vi_plant_node_status(const vi_plant_node *n, long k, vi_plant_status_msg *ps);

#ifdef __cplusplus
}
#endif
#endif
