/* libFuzzer target: the udp_multicast datagram parser (python-can's msgpack wire format, udpmc_codec.h).
 * Properties: a decoded frame has a valid length and ID for its type, and encoding it again gives a
 * datagram that decodes to the same frame. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "common/vi_error.h"
#include "io/udpmc_codec.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    vi_can_frame f, g;
    double ts = 0.0, ts2 = 0.0;
    if (vi_udpmc_decode(data, size, &f, &ts) != VI_OK) return 0;
    const int fd = (f.flags & VI_CAN_FLAG_FD) != 0;
    if ((!fd && f.len > 8) || (fd && !vi_can_fd_len_valid(f.len))) abort();
    if (f.id > ((f.flags & VI_CAN_FLAG_EXTENDED) ? 0x1FFFFFFFu : 0x7FFu)) abort();
    uint8_t buf[VI_UDPMC_MAX_DATAGRAM];
    const int n = vi_udpmc_encode(&f, ts, buf, sizeof buf);
    if (n <= 0) abort();
    if (vi_udpmc_decode(buf, (size_t)n, &g, &ts2) != VI_OK) abort();
    if (g.id != f.id || g.len != f.len || g.flags != f.flags || memcmp(g.data, f.data, f.len) != 0) abort();
    if (!(ts2 == ts || (ts != ts && ts2 != ts2))) abort(); /* the same timestamp (NaN stays NaN) */
    return 0;
}
