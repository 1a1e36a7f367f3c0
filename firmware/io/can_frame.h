/* One CAN or CAN FD frame as the varimp link carries it (independent of the backend). */
#ifndef VI_CAN_FRAME_H
#define VI_CAN_FRAME_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
    VI_CAN_MAX_DATA = 64,
    VI_CAN_FLAG_FD = 1u << 0,      /* CAN FD frame (else classic, len <= 8) */
    VI_CAN_FLAG_BRS = 1u << 1,     /* FD bit-rate switch */
    VI_CAN_FLAG_EXTENDED = 1u << 2 /* 29-bit identifier (else 11-bit) */
};

typedef struct vi_can_frame {
    uint32_t id;   /* 11- or 29-bit identifier, no flag bits */
    uint8_t len;   /* payload length in bytes: 0..8 classic, FD lengths up to 64 */
    uint8_t flags; /* VI_CAN_FLAG_* */
    uint8_t data[VI_CAN_MAX_DATA];
} vi_can_frame;

/* True for the payload lengths a CAN FD frame can have: 0..8, 12, 16, 20, 24, 32, 48, 64. */
static inline bool vi_can_fd_len_valid(unsigned len)
{
    return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 || len == 64;
}

/* True when the frame's id, length and flags form a frame that a CAN (FD) controller can send. */
static inline bool vi_can_frame_valid(const vi_can_frame *f)
{
    const uint32_t id_limit = (f->flags & VI_CAN_FLAG_EXTENDED) ? (1u << 29) : (1u << 11);
    if (f->id >= id_limit) return false;
    if (f->flags & VI_CAN_FLAG_FD) return vi_can_fd_len_valid(f->len);
    return f->len <= 8 && !(f->flags & VI_CAN_FLAG_BRS);
}

#ifdef __cplusplus
}
#endif
#endif
