#define _GNU_SOURCE
#include "app/heartbeat.h"

#include <string.h>
#include <time.h>

#include "common/vi_error.h"

static int64_t monotonic_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int vi_heartbeat_run(vi_can_link *link, const char *own_message, const double *own_values, const char *peer_message,
                     int64_t period_us, int64_t duration_us, volatile sig_atomic_t *running, vi_heartbeat_result *out)
{
    const vi_dbc_message *own = vi_dbc_find_name(own_message), *peer = vi_dbc_find_name(peer_message);
    if (!own || !peer || period_us <= 0) return VI_E_ARG;
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    memset(out, 0, sizeof *out);
    uint8_t counter = 0;
    const int64_t start = monotonic_us();
    int64_t next_send = start;
    while (*running && (duration_us < 0 || monotonic_us() - start < duration_us)) {
        const int64_t now = monotonic_us();
        if (now >= next_send) {
            vi_can_frame f;
            int rc = vi_frame_pack(own, own_values, counter++, &f);
            if (rc == VI_OK) rc = vi_can_send(link, &f);
            if (rc != VI_OK) return rc;
            out->sent++;
            next_send += period_us;
        }
        vi_can_frame f;
        const int got = vi_can_recv(link, &f, next_send - monotonic_us());
        if (got < 0) return got;
        if (got == 0) continue;
        const vi_dbc_message *m;
        double v[VI_DBC_MAX_SIGNALS];
        if (vi_frame_accept(&rx, &f, &m, v) == VI_OK && m == peer) out->peer_accepted++;
    }
    out->rx = rx.stats;
    return VI_OK;
}
