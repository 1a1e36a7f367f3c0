#include "protocol/frame_codec.h"

#include <string.h>

#include "common/vi_error.h"
#include "protocol/frame_auth.h"
#include "protocol/varimp_frames.h"

int vi_frame_pack(const vi_dbc_message *m, const double *phys, uint8_t counter, vi_can_frame *out)
{
    double v[VI_DBC_MAX_SIGNALS];
    memcpy(v, phys, sizeof(double) * m->n_signals);
    v[0] = 0.0; /* Crc and Counter (signals 0 and 1 of every varimp frame) are set by the seal */
    v[1] = 0.0;
    vi_can_frame f = {
        .id = m->id, .len = m->len, .flags = (uint8_t)(m->is_fd ? (VI_CAN_FLAG_FD | VI_CAN_FLAG_BRS) : 0)};
    const int rc = m->pack(v, f.data, sizeof f.data);
    if (rc != VI_OK) return rc;
    vi_frame_seal(&f, counter);
    *out = f;
    return VI_OK;
}

void vi_frame_rx_init(vi_frame_rx *rx, uint8_t max_gap, uint8_t max_refused)
{
    memset(rx, 0, sizeof *rx);
    for (size_t i = 0; i < VI_FRAME_MAX_MESSAGES; ++i) vi_counter_guard_init(&rx->counters[i], max_gap, max_refused);
}

uint64_t vi_frame_rx_refused(const vi_frame_rx_stats *s)
{
    return s->unknown_id + s->bad_length + s->bad_crc + s->bad_counter + s->bad_auth;
}

/* With authentication: a frame waits for its tag; the tag returns it. VI_OK with *f and *m the frame to take. */
static int authenticate(vi_frame_rx *rx, const vi_can_frame **f, const vi_dbc_message **m, const vi_dbc_message **m_out)
{
    if ((*m)->id != VI_AUTH_TAG_ID) return vi_frame_auth_on_frame(rx->auth, (int)(*m - vi_dbc_messages), *f);
    const vi_can_frame *held = NULL;
    int i;
    const int rc = vi_frame_auth_on_tag(rx->auth, *f, &held, &i);
    if (rc == VI_E_AUTH || rc == VI_E_FRESH) {
        rx->stats.bad_auth++;
        *m_out = i >= 0 ? &vi_dbc_messages[i] : NULL;
    }
    if (rc != VI_OK) return rc;
    *f = held;
    *m = &vi_dbc_messages[i];
    return VI_OK;
}

int vi_frame_accept(vi_frame_rx *rx, const vi_can_frame *frame, const vi_dbc_message **m_out, double *phys)
{
    const vi_can_frame *f = frame;
    const vi_dbc_message *m = vi_dbc_find(f->id);
    if (!m || (f->flags & VI_CAN_FLAG_EXTENDED)) {
        rx->stats.unknown_id++;
        return VI_E_UNKNOWN_ID;
    }
    const int fd = (f->flags & VI_CAN_FLAG_FD) != 0;
    if (f->len != m->len || fd != m->is_fd) {
        rx->stats.bad_length++;
        return VI_E_LENGTH;
    }
    if (vi_frame_check_crc(f) != VI_OK) {
        rx->stats.bad_crc++;
        return VI_E_CRC;
    }
    int skip_counter = m->id == VI_AUTH_TAG_ID; /* a tag's counter is its sender's, one of several */
    if (rx->auth) {
        const int rc = authenticate(rx, &f, &m, m_out);
        if (rc != VI_OK) return rc;
        skip_counter = m->id == VI_EMERGENCY_STOP_ID && f == frame; /* a stop that acts at once */
    }
    uint8_t lost = 0;
    vi_counter_guard *g = &rx->counters[m - vi_dbc_messages];
    if (!skip_counter && vi_counter_guard_accept(g, vi_frame_counter(f), &lost) != VI_OK) {
        rx->stats.bad_counter++;
        return VI_E_COUNTER;
    }
    rx->stats.lost += lost;
    double v[VI_DBC_MAX_SIGNALS];
    if (m->unpack(v, f->data, f->len) != VI_OK) {
        rx->stats.bad_length++;
        return VI_E_LENGTH;
    }
    memcpy(phys, v, sizeof(double) * m->n_signals);
    rx->stats.accepted++;
    *m_out = m;
    return VI_OK;
}
