/* End-to-end protection of varimp CAN frames (AUTOSAR-E2E style), as the DBC lays it out:
 * bytes 0-1 hold Crc (little-endian), byte 2 holds Counter.
 *
 * Crc = CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor) over the frame ID as
 * two little-endian bytes followed by data[2..len). Covering the ID catches a payload sent under the
 * wrong ID; covering the counter catches a counter corrupted in transit.
 * Counter increments by one (mod 256) per frame a sender sends under one ID. */
#ifndef VI_FRAME_GUARD_H
#define VI_FRAME_GUARD_H

#include <stddef.h>
#include <stdint.h>

#include "io/can_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_GUARD_BYTES = 3 }; /* Crc (2) + Counter (1) at the start of every frame */

/* CRC-16/CCITT-FALSE continued from crc over n bytes (start with crc = 0xFFFF). */
uint16_t vi_crc16_ccitt(uint16_t crc, const uint8_t *data, size_t n);

/* The Crc a frame must carry (f->len >= VI_GUARD_BYTES). */
uint16_t vi_frame_crc(const vi_can_frame *f);

/* Writes Counter = counter and then the matching Crc into an already packed frame. */
void vi_frame_seal(vi_can_frame *f, uint8_t counter);

/* VI_OK if the frame is long enough and its Crc matches, VI_E_LENGTH or VI_E_CRC otherwise. */
int vi_frame_check_crc(const vi_can_frame *f);

static inline uint8_t vi_frame_counter(const vi_can_frame *f) { return f->data[2]; }

/* Rolling-counter acceptance for one sender and ID.
 * Forward steps of 1..max_gap are accepted (gap - 1 frames were lost); a repeat (step 0) or a step
 * beyond max_gap (a stale or reordered frame, or a restarted sender) is refused with VI_E_COUNTER.
 * The first frame after init is taken as it comes; after max_refused consecutive refusals the last refused
 * counter becomes the reference, so a restarted sender is followed again from its next frame. */
typedef struct vi_counter_guard {
    uint8_t max_gap;     /* largest accepted forward step, 1..127 */
    uint8_t max_refused; /* consecutive refusals after which the next frame resynchronises */
    uint8_t last;        /* last accepted counter */
    uint8_t refused_run; /* consecutive refusals so far */
    uint8_t synced;      /* 0 until the first frame */
    uint32_t lost;       /* frames missing between accepted ones, total */
    uint32_t refused;    /* frames refused, total */
} vi_counter_guard;

void vi_counter_guard_init(vi_counter_guard *g, uint8_t max_gap, uint8_t max_refused);

/* VI_OK (accepted, *lost_out = frames lost before it, may be NULL) or VI_E_COUNTER. */
int vi_counter_guard_accept(vi_counter_guard *g, uint8_t counter, uint8_t *lost_out);

#ifdef __cplusplus
}
#endif
#endif
