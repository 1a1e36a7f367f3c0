/* python-can udp_multicast datagrams: the encoder against bytes written out by hand from the msgpack
 * spec, and the decoder against truncation, garbage and every field python-can's check refuses. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "io/udpmc_codec.h"

/* Frame id 0x123, data 01 02 03, classic, timestamp 1.5 s, as msgpack-python packs python-can's dict. */
static const uint8_t hand_datagram[] = {
    0x8B, 0xA9, 't', 'i', 'm', 'e', 's',  't',  'a',  'm',  'p',  0xCB, 0x3F, 0xF8, 0,    0,    0,    0,    0,    0,
    0xAE, 'a',  'r', 'b', 'i', 't', 'r',  'a',  't',  'i',  'o',  'n',  '_',  'i',  'd',  0xCD, 0x01, 0x23, 0xAE, 'i',
    's',  '_',  'e', 'x', 't', 'e', 'n',  'd',  'e',  'd',  '_',  'i',  'd',  0xC2, 0xAF, 'i',  's',  '_',  'r',  'e',
    'm',  'o',  't', 'e', '_', 'f', 'r',  'a',  'm',  'e',  0xC2, 0xAE, 'i',  's',  '_',  'e',  'r',  'r',  'o',  'r',
    '_',  'f',  'r', 'a', 'm', 'e', 0xC2, 0xA7, 'c',  'h',  'a',  'n',  'n',  'e',  'l',  0xC0, 0xA3, 'd',  'l',  'c',
    0x03, 0xA4, 'd', 'a', 't', 'a', 0xC4, 0x03, 0x01, 0x02, 0x03, 0xA5, 'i',  's',  '_',  'f',  'd',  0xC2, 0xAE, 'b',
    'i',  't',  'r', 'a', 't', 'e', '_',  's',  'w',  'i',  't',  'c',  'h',  0xC2, 0xB5, 'e',  'r',  'r',  'o',  'r',
    '_',  's',  't', 'a', 't', 'e', '_',  'i',  'n',  'd',  'i',  'c',  'a',  't',  'o',  'r',  0xC2,
};

static void test_encode_matches_hand_bytes(void **state)
{
    (void)state;
    const vi_can_frame f = {.id = 0x123, .len = 3, .flags = 0, .data = {1, 2, 3}};
    uint8_t buf[VI_UDPMC_MAX_DATAGRAM];
    const int n = vi_udpmc_encode(&f, 1.5, buf, sizeof buf);
    assert_int_equal(n, (int)sizeof hand_datagram);
    assert_memory_equal(buf, hand_datagram, sizeof hand_datagram);
    assert_int_equal(vi_udpmc_encode(&f, 1.5, buf, 20), VI_E_ARG); /* too small a buffer */
    const vi_can_frame bad = {.id = 0x800, .len = 3};              /* 12-bit id in an 11-bit frame */
    assert_int_equal(vi_udpmc_encode(&bad, 1.5, buf, sizeof buf), VI_E_MALFORMED);
}

static void test_decode_hand_bytes_and_fd_round_trip(void **state)
{
    (void)state;
    vi_can_frame f;
    double ts = 0;
    assert_int_equal(vi_udpmc_decode(hand_datagram, sizeof hand_datagram, &f, &ts), VI_OK);
    assert_int_equal(f.id, 0x123);
    assert_int_equal(f.len, 3);
    assert_int_equal(f.flags, 0);
    assert_true(ts == 1.5);
    assert_int_equal(f.data[2], 3);

    vi_can_frame fd = {
        .id = 0x1ABCDEF0 & 0x1FFFFFFF, .len = 64, .flags = VI_CAN_FLAG_FD | VI_CAN_FLAG_BRS | VI_CAN_FLAG_EXTENDED};
    for (int i = 0; i < 64; ++i) fd.data[i] = (uint8_t)(255 - i);
    uint8_t buf[VI_UDPMC_MAX_DATAGRAM];
    const int n = vi_udpmc_encode(&fd, 12345.25, buf, sizeof buf);
    assert_true(n > 64);
    vi_can_frame back;
    assert_int_equal(vi_udpmc_decode(buf, (size_t)n, &back, &ts), VI_OK);
    assert_int_equal(back.id, fd.id);
    assert_int_equal(back.flags, fd.flags);
    assert_memory_equal(back.data, fd.data, 64);
    assert_true(ts == 12345.25);
}

static void test_every_truncation_is_refused(void **state)
{
    (void)state;
    vi_can_frame f;
    for (size_t n = 0; n < sizeof hand_datagram; ++n)
        assert_int_equal(vi_udpmc_decode(hand_datagram, n, &f, NULL), VI_E_MALFORMED);
    uint8_t longer[sizeof hand_datagram + 1];
    memcpy(longer, hand_datagram, sizeof hand_datagram);
    longer[sizeof hand_datagram] = 0xC0; /* trailing byte */
    assert_int_equal(vi_udpmc_decode(longer, sizeof longer, &f, NULL), VI_E_MALFORMED);
}

/* A copy of hand_datagram with the byte after the key `key` replaced by `value` (same length). */
static void with_value(uint8_t *out, const char *key, uint8_t value)
{
    memcpy(out, hand_datagram, sizeof hand_datagram);
    const size_t klen = strlen(key);
    for (size_t i = 0; i + klen + 1 < sizeof hand_datagram; ++i) {
        if (hand_datagram[i] == (0xA0 | klen) && memcmp(hand_datagram + i + 1, key, klen) == 0) {
            out[i + 1 + klen] = value;
            return;
        }
    }
    fail_msg("key %s not in the datagram", key);
}

static void test_fields_python_can_refuses(void **state)
{
    (void)state;
    uint8_t d[sizeof hand_datagram];
    vi_can_frame f;
    with_value(d, "dlc", 0x04); /* dlc != len(data) */
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_E_MALFORMED);
    with_value(d, "is_extended_id", 0x01); /* not a bool */
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_E_MALFORMED);
    with_value(d, "is_remote_frame", 0xC3); /* a well-formed remote frame: not used by varimp */
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_E_UNSUPPORTED);
    with_value(d, "is_error_frame", 0xC3);
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_E_UNSUPPORTED);
    with_value(d, "bitrate_switch", 0xC3); /* BRS on a classic frame */
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_E_MALFORMED);
    with_value(d, "channel", 0xC4); /* bin8 of unknown length where a str or nil belongs */
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_E_MALFORMED);

    memcpy(d, hand_datagram, sizeof d);
    assert_int_equal(d[35], 0xCD); /* the uint16 of arbitration_id 0x0123 */
    d[36] = 0x08;                  /* arbitration_id 0x0823: beyond 11 bits */
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_E_MALFORMED);

    memcpy(d, hand_datagram, sizeof d);
    d[2] = 'T'; /* unknown key "Timestamp" */
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_E_MALFORMED);
    const uint8_t twice[] = {0x84, 0xAE, 'a',  'r',  'b', 'i',  't', 'r',  'a',  't', 'i', 'o', 'n',  '_',
                             'i',  'd',  0x05, 0xA3, 'd', 'l',  'c', 0x00, 0xA3, 'd', 'l', 'c', 0x00, /* key repeated */
                             0xA4, 'd',  'a',  't',  'a', 0xC4, 0x00};
    assert_int_equal(vi_udpmc_decode(twice, sizeof twice, &f, NULL), VI_E_MALFORMED);
}

static void test_defaults_like_python_can(void **state)
{
    (void)state;
    /* {"arbitration_id": 5, "data": b"\x09"}: python-can takes is_extended_id = True when it is missing */
    const uint8_t d[] = {0x82, 0xAE, 'a', 'r',  'b',  'i', 't', 'r', 'a', 't',  'i',  'o', 'n',
                         '_',  'i',  'd', 0x05, 0xA4, 'd', 'a', 't', 'a', 0xC4, 0x01, 0x09};
    vi_can_frame f;
    assert_int_equal(vi_udpmc_decode(d, sizeof d, &f, NULL), VI_OK);
    assert_int_equal(f.flags, VI_CAN_FLAG_EXTENDED);
    assert_int_equal(f.id, 5);
    /* 9 data bytes without is_fd */
    const uint8_t nine[] = {0x82, 0xAE, 'a', 'r', 'b', 'i',  't',  'r', 'a', 't', 'i', 'o', 'n', '_', 'i', 'd', 0x05,
                            0xA4, 'd',  'a', 't', 'a', 0xC4, 0x09, 1,   2,   3,   4,   5,   6,   7,   8,   9};
    assert_int_equal(vi_udpmc_decode(nine, sizeof nine, &f, NULL), VI_E_MALFORMED);
}

static void test_garbage_never_crashes(void **state)
{
    (void)state;
    uint8_t buf[300];
    uint32_t x = 12345u;
    vi_can_frame f;
    unsigned accepted = 0;
    for (int round = 0; round < 20000; ++round) {
        const size_t n = (size_t)(round % 300);
        for (size_t i = 0; i < n; ++i) {
            x = x * 1664525u + 1013904223u;
            buf[i] = (uint8_t)(x >> 24);
        }
        if (round % 3 == 0 && n > 0) buf[0] = 0x8B; /* a map header, so the parser goes deeper */
        const int rc = vi_udpmc_decode(buf, n, &f, NULL);
        assert_true(rc == VI_OK || rc == VI_E_MALFORMED || rc == VI_E_UNSUPPORTED);
        accepted += rc == VI_OK;
    }
    assert_int_equal(accepted, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_matches_hand_bytes),   cmocka_unit_test(test_decode_hand_bytes_and_fd_round_trip),
        cmocka_unit_test(test_every_truncation_is_refused), cmocka_unit_test(test_fields_python_can_refuses),
        cmocka_unit_test(test_defaults_like_python_can),    cmocka_unit_test(test_garbage_never_crashes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
