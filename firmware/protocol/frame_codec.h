/* DBC frames on the link: pack physical values into a sealed frame, and accept received frames only when
 * their ID, length, CRC and rolling counter hold (see frame_guard.h). Rejections are counted by cause. */
#ifndef VI_FRAME_CODEC_H
#define VI_FRAME_CODEC_H

#include <stdint.h>

#include "io/can_frame.h"
#include "protocol/dbc_table.h"
#include "protocol/frame_guard.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_FRAME_MAX_MESSAGES = 16 };

/* Packs phys[m->n_signals] (the values of Crc and Counter are ignored) into out with the DBC's ID,
 * length and frame type, then seals it with counter and its CRC. VI_OK, VI_E_NONFINITE or VI_E_RANGE. */
int vi_frame_pack(const vi_dbc_message *m, const double *phys, uint8_t counter, vi_can_frame *out);

typedef struct vi_frame_rx_stats {
    uint64_t accepted;
    uint64_t unknown_id;
    uint64_t bad_length; /* length differs from the DBC, or FD/classic type differs */
    uint64_t bad_crc;
    uint64_t bad_counter; /* repeated or out-of-order counter */
    uint64_t lost;        /* frames missing according to the counters of accepted frames */
    uint64_t bad_auth;    /* with authentication: tags refused (MAC, freshness; frame_auth.h counts which) */
} vi_frame_rx_stats;

struct vi_frame_auth;

typedef struct vi_frame_rx {
    vi_counter_guard counters[VI_FRAME_MAX_MESSAGES]; /* per DBC message, indexed like vi_dbc_messages */
    vi_frame_rx_stats stats;
    struct vi_frame_auth *auth; /* NULL: frames are taken as they come; else each waits for its tag (frame_auth.h) */
} vi_frame_rx;

/* max_gap, max_refused: see vi_counter_guard_init. */
void vi_frame_rx_init(vi_frame_rx *rx, uint8_t max_gap, uint8_t max_refused);
/* Frames refused so far, for every reason (unknown id, length, CRC, counter, authentication). */
uint64_t vi_frame_rx_refused(const vi_frame_rx_stats *s);

/* Checks f; on VI_OK *m_out is its DBC message and phys[n_signals] its decoded values. Otherwise returns
 * VI_E_UNKNOWN_ID, VI_E_LENGTH, VI_E_CRC or VI_E_COUNTER, counts it, and leaves phys untouched.
 * With rx->auth a frame is held (VI_E_PENDING) until its AuthTag, and the tag is what returns the frame: VI_OK with
 * *m_out the frame's message, or VI_E_AUTH / VI_E_FRESH with *m_out the message the tag named (NULL if none), so
 * that a node answers a refused state as a refused state. Without it an AuthTag is taken like any message, except
 * that its counter is not checked (several nodes send tags). */
int vi_frame_accept(vi_frame_rx *rx, const vi_can_frame *f, const vi_dbc_message **m_out, double *phys);

#ifdef __cplusplus
}
#endif
#endif
