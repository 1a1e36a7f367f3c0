#include "protocol/frame_guard.h"

#include "common/vi_error.h"

/* Byte at a time without a table: x is the byte's 8 bits of the CRC register after the XOR, and
 * x ^= x >> 4 folds in the feedback that polynomial 0x1021's bit 12 sends back into the same byte; the
 * three shifts are the polynomial's terms x^12, x^5 and 1. Equal to the bitwise definition (tested)
 * at ~1/8 of its work, which every frame pays twice (seal and check). */
uint16_t vi_crc16_ccitt(uint16_t crc, const uint8_t *data, size_t n)
{
    uint16_t r = crc;
    for (size_t i = 0; i < n; ++i) {
        uint16_t x = (uint16_t)(((r >> 8) ^ data[i]) & 0xFFu);
        x ^= (uint16_t)(x >> 4);
        r = (uint16_t)((r << 8) ^ (x << 12) ^ (x << 5) ^ x);
    }
    return r;
}

uint16_t vi_frame_crc(const vi_can_frame *f)
{
    const uint8_t id_le[2] = {(uint8_t)(f->id & 0xFFu), (uint8_t)((f->id >> 8) & 0xFFu)};
    uint16_t crc = vi_crc16_ccitt(0xFFFFu, id_le, sizeof id_le);
    return vi_crc16_ccitt(crc, f->data + 2, (size_t)f->len - 2u);
}

void vi_frame_seal(vi_can_frame *f, uint8_t counter)
{
    f->data[2] = counter;
    const uint16_t crc = vi_frame_crc(f);
    f->data[0] = (uint8_t)(crc & 0xFFu);
    f->data[1] = (uint8_t)(crc >> 8);
}

int vi_frame_check_crc(const vi_can_frame *f)
{
    if (f->len < VI_GUARD_BYTES) return VI_E_LENGTH;
    const uint16_t carried = (uint16_t)(f->data[0] | (f->data[1] << 8));
    return carried == vi_frame_crc(f) ? VI_OK : VI_E_CRC;
}

void vi_counter_guard_init(vi_counter_guard *g, uint8_t max_gap, uint8_t max_refused)
{
    *g = (vi_counter_guard){0};
    g->max_gap = (max_gap < 1) ? 1 : (max_gap > 127 ? 127 : max_gap);
    g->max_refused = max_refused < 1 ? 1 : max_refused;
}

int vi_counter_guard_accept(vi_counter_guard *g, uint8_t counter, uint8_t *lost_out)
{
    uint8_t lost = 0;
    if (g->synced) {
        const uint8_t step = (uint8_t)(counter - g->last);
        if (step == 0 || step > g->max_gap) {
            g->refused++;
            if (++g->refused_run < g->max_refused) return VI_E_COUNTER;
            /* A sender that restarted keeps being refused forever otherwise: resynchronise. */
            g->refused_run = 0;
            g->last = counter;
            return VI_E_COUNTER;
        }
        lost = (uint8_t)(step - 1);
        g->lost += lost;
    }
    g->synced = 1;
    g->last = counter;
    g->refused_run = 0;
    if (lost_out) *lost_out = lost;
    return VI_OK;
}
