/* CRC, seal and rolling counter of varimp frames (frame_guard), and frame acceptance (frame_codec). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "protocol/frame_codec.h"
#include "protocol/frame_guard.h"

static void test_crc16_check_value(void **state)
{
    (void)state;
    /* The catalogued check value of CRC-16/CCITT-FALSE: crc("123456789") = 0x29B1. */
    const uint8_t msg[] = "123456789";
    assert_int_equal(vi_crc16_ccitt(0xFFFF, msg, 9), 0x29B1);
    assert_int_equal(vi_crc16_ccitt(0xFFFF, msg, 0), 0xFFFF);
    /* continuing over a split equals one pass */
    assert_int_equal(vi_crc16_ccitt(vi_crc16_ccitt(0xFFFF, msg, 4), msg + 4, 5), 0x29B1);
}

/* The definition: shift the message through the register a bit at a time, XOR 0x1021 on a carry. */
static uint16_t crc16_bitwise(uint16_t crc, const uint8_t *data, size_t n)
{
    uint32_t r = crc;
    for (size_t i = 0; i < n; ++i) {
        r ^= (uint32_t)data[i] << 8;
        for (int b = 0; b < 8; ++b) r = (r & 0x8000u) ? ((r << 1) ^ 0x1021u) : (r << 1);
        r &= 0xFFFFu;
    }
    return (uint16_t)r;
}

static void test_crc16_equals_the_bitwise_definition(void **state)
{
    (void)state;
    /* Every (register, byte) pair: the CRC is this one-byte step repeated, so equal steps give equal
     * CRCs for every message. */
    long differ = 0;
    for (uint32_t crc = 0; crc <= 0xFFFFu; ++crc)
        for (uint32_t b = 0; b <= 0xFFu; ++b) {
            const uint8_t byte = (uint8_t)b;
            differ += vi_crc16_ccitt((uint16_t)crc, &byte, 1) != crc16_bitwise((uint16_t)crc, &byte, 1);
        }
    assert_int_equal(differ, 0);
    /* and whole frames of every CAN FD length, from a fixed pseudo-random stream */
    uint8_t msg[64];
    uint32_t lcg = 12345u;
    for (size_t n = 0; n <= sizeof msg; ++n) {
        for (size_t i = 0; i < n; ++i) msg[i] = (uint8_t)((lcg = lcg * 1103515245u + 12345u) >> 16);
        assert_int_equal(vi_crc16_ccitt(0xFFFF, msg, n), crc16_bitwise(0xFFFF, msg, n));
    }
}

static void test_frame_crc_by_hand(void **state)
{
    (void)state;
    /* id 0x010, data = [crc, crc, counter 0x07, 0x01, 0x02]: the CRC covers 10 00 07 01 02 */
    vi_can_frame f = {.id = 0x010, .len = 5, .data = {0, 0, 0, 0x01, 0x02}};
    vi_frame_seal(&f, 0x07);
    const uint8_t covered[] = {0x10, 0x00, 0x07, 0x01, 0x02};
    const uint16_t want = vi_crc16_ccitt(0xFFFF, covered, sizeof covered);
    assert_int_equal(f.data[2], 0x07);
    assert_int_equal(f.data[0] | (f.data[1] << 8), want);
    assert_int_equal(vi_frame_check_crc(&f), VI_OK);
}

static void test_seal_detects_corruption(void **state)
{
    (void)state;
    vi_can_frame f = {.id = 0x100, .len = 64, .flags = VI_CAN_FLAG_FD};
    for (int i = 3; i < 64; ++i) f.data[i] = (uint8_t)(i * 37);
    vi_frame_seal(&f, 200);
    assert_int_equal(vi_frame_check_crc(&f), VI_OK);
    for (int byte = 0; byte < 64; ++byte) {
        for (int bit = 0; bit < 8; ++bit) {
            vi_can_frame g = f;
            g.data[byte] ^= (uint8_t)(1u << bit);
            assert_int_equal(vi_frame_check_crc(&g), VI_E_CRC);
        }
    }
    vi_can_frame other_id = f;
    other_id.id = 0x110;
    assert_int_equal(vi_frame_check_crc(&other_id), VI_E_CRC);
    vi_can_frame short_frame = f;
    short_frame.len = 2;
    assert_int_equal(vi_frame_check_crc(&short_frame), VI_E_LENGTH);
}

static void test_counter_guard(void **state)
{
    (void)state;
    vi_counter_guard g;
    vi_counter_guard_init(&g, 4, 3);
    uint8_t lost = 99;
    assert_int_equal(vi_counter_guard_accept(&g, 250, &lost), VI_OK); /* first frame syncs */
    assert_int_equal(lost, 0);
    assert_int_equal(vi_counter_guard_accept(&g, 251, &lost), VI_OK);
    assert_int_equal(vi_counter_guard_accept(&g, 251, &lost), VI_E_COUNTER); /* repeat */
    assert_int_equal(vi_counter_guard_accept(&g, 250, &lost), VI_E_COUNTER); /* older */
    assert_int_equal(vi_counter_guard_accept(&g, 254, &lost), VI_OK);        /* 2 lost */
    assert_int_equal(lost, 2);
    assert_int_equal(vi_counter_guard_accept(&g, 2, &lost), VI_OK); /* wraps: 255, 0, 1 lost */
    assert_int_equal(lost, 3);
    assert_int_equal(g.lost, 5u);
    assert_int_equal(vi_counter_guard_accept(&g, 7, &lost), VI_E_COUNTER); /* gap 5 > max_gap 4 */
    /* a restarted sender: after max_refused refusals in a row the guard follows it again */
    assert_int_equal(vi_counter_guard_accept(&g, 100, &lost), VI_E_COUNTER);
    assert_int_equal(vi_counter_guard_accept(&g, 101, &lost), VI_E_COUNTER);
    assert_int_equal(vi_counter_guard_accept(&g, 102, &lost), VI_OK);
    assert_int_equal(g.refused, 5u);
}

static void test_pack_then_accept(void **state)
{
    (void)state;
    const vi_dbc_message *js = vi_dbc_find_name("JointState"), *es = vi_dbc_find_name("EmergencyStop");
    assert_non_null(js);
    assert_non_null(es);
    double v[VI_DBC_MAX_SIGNALS] = {0}, back[VI_DBC_MAX_SIGNALS];
    const int q3 = vi_dbc_signal_index(js, "Q3"), step = vi_dbc_signal_index(js, "Step");
    v[q3] = -1.234567;
    v[step] = 4000000000.0;
    vi_can_frame f;
    assert_int_equal(vi_frame_pack(js, v, 9, &f), VI_OK);
    assert_int_equal(f.len, 64);
    assert_int_equal(f.flags, VI_CAN_FLAG_FD | VI_CAN_FLAG_BRS);
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 8, 4);
    const vi_dbc_message *got = NULL;
    assert_int_equal(vi_frame_accept(&rx, &f, &got, back), VI_OK);
    assert_ptr_equal(got, js);
    assert_true(back[q3] == -1.234567);
    assert_true(back[step] == 4000000000.0);
    assert_true(back[1] == 9.0);

    assert_int_equal(vi_frame_accept(&rx, &f, &got, back), VI_E_COUNTER); /* the same frame again */
    vi_can_frame wrong_len = f;
    wrong_len.len = 48;
    assert_int_equal(vi_frame_accept(&rx, &wrong_len, &got, back), VI_E_LENGTH);
    vi_can_frame classic = f;
    classic.flags = 0;
    assert_int_equal(vi_frame_accept(&rx, &classic, &got, back), VI_E_LENGTH);
    vi_can_frame bad_crc = f;
    bad_crc.data[40] ^= 0x10;
    assert_int_equal(vi_frame_accept(&rx, &bad_crc, &got, back), VI_E_CRC);
    vi_can_frame unknown = f;
    unknown.id = 0x7FF;
    assert_int_equal(vi_frame_accept(&rx, &unknown, &got, back), VI_E_UNKNOWN_ID);

    assert_int_equal(vi_frame_pack(es, v, 1, &f), VI_OK); /* the classic frame of the DBC */
    assert_int_equal(f.len, 8);
    assert_int_equal(f.flags, 0);
    assert_int_equal(vi_frame_accept(&rx, &f, &got, back), VI_OK);
    assert_int_equal(rx.stats.accepted, 2u);
    assert_int_equal(rx.stats.bad_counter, 1u);
    assert_int_equal(rx.stats.bad_length, 2u);
    assert_int_equal(rx.stats.bad_crc, 1u);
    assert_int_equal(rx.stats.unknown_id, 1u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc16_check_value), cmocka_unit_test(test_crc16_equals_the_bitwise_definition),
        cmocka_unit_test(test_frame_crc_by_hand), cmocka_unit_test(test_seal_detects_corruption),
        cmocka_unit_test(test_counter_guard),     cmocka_unit_test(test_pack_then_accept),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
