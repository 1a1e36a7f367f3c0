/* libFuzzer target: the CAN frame acceptance of the controller and the plant (frame_codec.h: ID, length,
 * CRC, rolling counter, then the DBC decode). Input: byte 0 flags (bit 0 FD, bit 1 extended ID, bit 2 seal
 * the frame with its own counter so CRC passes and the counter and decode paths are reached), bytes 1-2
 * the ID (little-endian, 11 bits), byte 3 the length, then the payload. The receiver state persists across
 * inputs, as on a bus. Properties: an accepted frame names a DBC message and every decoded value is finite. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "common/vi_error.h"
#include "protocol/frame_codec.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static vi_frame_rx rx;
    static int ready;
    if (!ready) {
        vi_frame_rx_init(&rx, 16, 8);
        ready = 1;
    }
    if (size < 4) return 0;
    vi_can_frame f;
    memset(&f, 0, sizeof f);
    f.flags = (uint8_t)((data[0] & 1u ? VI_CAN_FLAG_FD : 0u) | (data[0] & 2u ? VI_CAN_FLAG_EXTENDED : 0u));
    f.id = (uint32_t)(data[1] | (data[2] << 8)) & 0x7FFu;
    f.len = data[3] > VI_CAN_MAX_DATA ? VI_CAN_MAX_DATA : data[3];
    const size_t n = size - 4 < f.len ? size - 4 : f.len;
    memcpy(f.data, data + 4, n);
    if ((data[0] & 4u) && f.len >= VI_GUARD_BYTES) vi_frame_seal(&f, vi_frame_counter(&f));
    const vi_dbc_message *m = NULL;
    double phys[VI_DBC_MAX_SIGNALS];
    if (vi_frame_accept(&rx, &f, &m, phys) == VI_OK) {
        if (!m) abort();
        for (int i = 0; i < m->n_signals; ++i)
            if (!isfinite(phys[i])) abort();
    }
    return 0;
}
