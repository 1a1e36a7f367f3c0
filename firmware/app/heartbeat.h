/* Status heartbeat between varimp_ctrl and varimp_plant until the closed loop lands: each side sends its
 * status frame (CtrlStatus / PlantStatus) every period and accepts the peer's, for a given duration. */
#ifndef VI_HEARTBEAT_H
#define VI_HEARTBEAT_H

#include <signal.h>
#include <stdint.h>

#include "io/can_link.h"
#include "protocol/frame_codec.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vi_heartbeat_result {
    uint64_t sent;             /* own status frames sent */
    uint64_t peer_accepted;    /* peer status frames accepted */
    vi_frame_rx_stats rx;      /* every frame received, by verdict */
} vi_heartbeat_result;

/* Sends own_message (a DBC status message: its values are set through own_values, n_signals long)
 * every period_us for duration_us (< 0: until *running is 0) and counts peer_message frames.
 * VI_OK or the link's error code. */
int vi_heartbeat_run(vi_can_link *link, const char *own_message, const double *own_values, const char *peer_message,
                     int64_t period_us, int64_t duration_us, volatile sig_atomic_t *running, vi_heartbeat_result *out);

#ifdef __cplusplus
}
#endif
#endif
