/* Benchmark of the per-frame work on the 1 kHz path: DBC pack + seal, accept (CRC, counter, unpack) and
 * the udp_multicast datagram encode/decode, in ns per call. Prints JSON. */
#define _GNU_SOURCE
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "common/vi_error.h"
#include "io/udpmc_codec.h"
#include "protocol/frame_codec.h"

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static volatile unsigned sink;

int main(void)
{
    enum { N = 200000 };
    const vi_dbc_message *js = NULL;
    for (size_t i = 0; i < vi_dbc_message_count; ++i)
        if (strcmp(vi_dbc_messages[i].name, "JointState") == 0) js = &vi_dbc_messages[i];
    if (!js) return 1;
    double v[VI_DBC_MAX_SIGNALS];
    for (int i = 0; i < js->n_signals; ++i)
        v[i] = js->signals[i].minimum + 0.37 * (js->signals[i].maximum - js->signals[i].minimum);
    vi_can_frame f;
    double t0 = now_ns();
    for (unsigned k = 0; k < N; ++k) {
        v[3] = 0.000001 * (k & 1023);
        if (vi_frame_pack(js, v, (uint8_t)k, &f) != VI_OK) return 1;
        sink += f.data[0];
    }
    const double pack_ns = (now_ns() - t0) / N;

    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    vi_can_frame frames[256];
    for (unsigned k = 0; k < 256; ++k) vi_frame_pack(js, v, (uint8_t)k, &frames[k]);
    double out[VI_DBC_MAX_SIGNALS];
    const vi_dbc_message *m;
    t0 = now_ns();
    for (unsigned k = 0; k < N; ++k) {
        if (vi_frame_accept(&rx, &frames[k & 255], &m, out) != VI_OK) return 1;
        sink += (unsigned)out[3];
    }
    const double accept_ns = (now_ns() - t0) / N;

    uint8_t dgram[VI_UDPMC_MAX_DATAGRAM];
    int len = 0;
    t0 = now_ns();
    for (unsigned k = 0; k < N; ++k) {
        len = vi_udpmc_encode(&frames[k & 255], 1.0 + k, dgram, sizeof dgram);
        sink += (unsigned)len;
    }
    const double enc_ns = (now_ns() - t0) / N;
    vi_can_frame back;
    t0 = now_ns();
    for (unsigned k = 0; k < N; ++k) {
        if (vi_udpmc_decode(dgram, (size_t)len, &back, NULL) != VI_OK) return 1;
        sink += back.data[5];
    }
    const double dec_ns = (now_ns() - t0) / N;
    printf("{\"benchmark\": \"codec\", \"iterations\": %d, \"frame\": \"JointState (64 bytes)\",\n"
           " \"pack_and_seal_ns\": %.1f, \"accept_ns\": %.1f, \"udpmc_encode_ns\": %.1f, \"udpmc_decode_ns\": %.1f,\n"
           " \"udpmc_datagram_bytes\": %d, \"per_1ms_cycle_percent\": %.4f}\n",
           N, pack_ns, accept_ns, enc_ns, dec_ns, len, 100.0 * (pack_ns + accept_ns) * 3 / 1e6);
    return 0;
}
