/* A seeded fault model of the CAN link, in the send path of the node that opens it:
 *
 *   faulty:OPTION=VALUE,...:URI     e.g. faulty:drop=0.05,burst=4,seed=7:shm:run1
 *
 *   drop=P          a frame is lost on its way (0..1); with burst=L the losses come in bursts of mean length L
 *                   (Gilbert-Elliott: the bad state drops every frame, entered so that P of the frames are lost)
 *   corrupt=P       each transmission is hit by a bit error with probability P: the receivers' error frame makes
 *                   the sender's transmit error counter rise by 8 and the frame is sent again (ISO 11898-1
 *                   fault confinement; a success lowers the counter by 1); at 128 the node is error passive, at
 *                   256 bus-off: silent, every frame it sends is lost, until it recovers after busoff_ms with
 *                   its counter at 0
 *   busoff_ms=T     the bus-off recovery (default 1.408: 128 x 11 recessive bits at 1 Mbit/s)
 *   reorder=P       a frame goes out after the next one
 *   delay_ms=D, jitter_ms=J  real time only: a frame is held D + J u (u uniform in [-1, 1], never below 0) by the
 *                   wall clock and sent by the first send or receive of the link after that (in lock-step a
 *                   held command is stale by the protocol's rule: delay the loop with the plant's
 *                   --command-delay-ms instead)
 *   seed=N          the draws' seed (default 1)
 *   clock=wall|steps  what busoff_ms counts: the wall clock (default), or 1 ms per batch this node sends (one
 *                   per plant step in lock-step), so a lock-step run with a seed is the same run every time
 *
 * Each ID draws from a xorshift64* stream of its own (seeded by seed and ID), in a fixed order per frame, so the same
 * frames of an ID meet the same faults whatever the other IDs do (a controller's CtrlStatus carries a wall-clock
 * step time; its fate must not move the commands'). A frame that repeats the previous one of its ID unchanged from
 * byte 3 on (varimp frames carry their CRC and counter in bytes 0-2) passes untouched and draws nothing: the plant
 * repeats its first state until a controller answers, as often as the wall clock says, and a lock-step run must
 * not depend on it. Bit errors count on the node's one error counter, so with corrupt > 0 the IDs' fates meet in
 * bus-off. What the model did is counted (vi_can_fault_stats). */
#ifndef VI_CAN_FAULT_H
#define VI_CAN_FAULT_H

#include <stdint.h>

#include "io/can_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_CAN_FAULT_HELD = 64, VI_CAN_FAULT_IDS = 16, VI_CAN_TEC_PASSIVE = 128, VI_CAN_TEC_BUSOFF = 256 };

typedef struct vi_can_fault_params {
    double drop, burst, corrupt, reorder; /* probabilities; burst: mean burst length in frames (0 or 1: none) */
    double delay_ms, jitter_ms, busoff_ms;
    uint64_t seed;
    int clock_steps; /* 1: busoff_ms counts 1 ms per batch sent */
} vi_can_fault_params;

typedef struct vi_can_fault_stats {
    uint64_t dropped;        /* frames lost by drop (and burst) */
    uint64_t errors;         /* transmissions hit by a bit error (error frames) */
    uint64_t busoff;         /* bus-off episodes */
    uint64_t busoff_dropped; /* frames lost while bus-off */
    uint64_t reordered;      /* frames sent after the next one */
    uint64_t delayed;        /* frames held by delay_ms / jitter_ms */
    uint64_t repeats;        /* frames that repeated the one before them unchanged (passed untouched) */
    uint32_t tec_max;        /* the highest transmit error counter reached */
} vi_can_fault_stats;

/* What the model keeps per ID: its draws' stream, its loss burst, the last frame it sent. */
typedef struct vi_can_fault_id {
    uint32_t id;
    uint64_t rng;
    int bad;            /* Gilbert-Elliott: in a loss burst */
    uint64_t last_hash; /* of the last frame, from byte 3 on */
} vi_can_fault_id;

typedef struct vi_can_fault {
    vi_can_fault_params p;
    uint32_t tec;  /* transmit error counter */
    double now_ms; /* clock = steps: 1 ms per batch */
    double busoff_until_ms;
    int has_reorder; /* a frame waits to go after the next */
    vi_can_frame reorder;
    int held; /* delayed frames waiting, in send order */
    vi_can_frame held_f[VI_CAN_FAULT_HELD];
    double held_due_ms[VI_CAN_FAULT_HELD];
    int ids; /* IDs seen, up to VI_CAN_FAULT_IDS (later ones share the last slot) */
    vi_can_fault_id id[VI_CAN_FAULT_IDS];
    vi_can_fault_stats stats;
} vi_can_fault;

/* The options of a faulty: URI (text up to the ':' before the inner URI). VI_OK, or VI_E_ARG with why[size] naming
 * the option. */
int vi_can_fault_parse(const char *options, vi_can_fault_params *p, char *why, int size);
void vi_can_fault_init(vi_can_fault *m, const vi_can_fault_params *p);

/* The frames to send now, of in[n] sent at now_ms (wall clock [ms], unread with clock = steps): into out[*n_out]
 * (out_max >= n + 2), in the order they go on the bus. Pure. */
void vi_can_fault_apply(vi_can_fault *m, double now_ms, const vi_can_frame *in, int n, vi_can_frame *out, int out_max,
                        int *n_out);
/* Delayed frames whose time has come at now_ms (wall clock [ms]; with clock = steps the model's own, the batches
 * sent), into out[*n_out] (at most out_max). Pure. */
void vi_can_fault_due(vi_can_fault *m, double now_ms, vi_can_frame *out, int out_max, int *n_out);

#ifdef __cplusplus
}
#endif
#endif
