/* The telemetry type through LCM's memq transport (one process): every field comes back as sent, and
 * encoding into a caller's fixed buffer needs no allocation. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <lcm/lcm.h>

#include "varimp_telemetry_t.h"

static varimp_telemetry_t received;
static int n_received;

static void on_telemetry(const lcm_recv_buf_t *rbuf, const char *channel, const varimp_telemetry_t *msg, void *user)
{
    (void)rbuf;
    (void)user;
    assert_string_equal(channel, "VARIMP_TELEMETRY");
    received = *msg;
    n_received++;
}

static void fill(varimp_telemetry_t *m)
{
    memset(m, 0, sizeof *m);
    m->utime_us = 1234567890123LL;
    m->seq = 42;
    m->plant_step = 41;
    m->mode = 3;
    m->state = 2;
    m->fault_bits = 0x40000001;
    for (int i = 0; i < 7; ++i) {
        m->q_rad[i] = 0.1 * i - 0.3;
        m->dq_rad_s[i] = -0.01 * i;
        m->tau_cmd_Nm[i] = 1.5 * i;
    }
    for (int i = 0; i < 9; ++i) {
        m->K_trans_N_m[i] = 1000.0 + i;
        m->D_rot_Nms_rad[i] = 0.5 * i;
    }
    m->O_quat_EE[0] = 1.0;
    m->tank_energy_J = 0.75;
    m->O_F_human_N[2] = -12.5;
    m->step_time_us = 87.5f;
    m->overruns = 7;
    m->can_rx_rejects = 3;
}

static void test_memq_round_trip(void **state)
{
    (void)state;
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    varimp_telemetry_t_subscription_t *sub = varimp_telemetry_t_subscribe(lcm, "VARIMP_TELEMETRY", on_telemetry, NULL);
    assert_non_null(sub);
    varimp_telemetry_t sent;
    fill(&sent);
    /* encode into a fixed buffer, as the control loop does, and publish the bytes */
    uint8_t buf[2048];
    const int size = varimp_telemetry_t_encoded_size(&sent);
    assert_true(size > 0 && size <= (int)sizeof buf);
    assert_int_equal(varimp_telemetry_t_encode(buf, 0, (int)sizeof buf, &sent), size);
    assert_int_equal(lcm_publish(lcm, "VARIMP_TELEMETRY", buf, (unsigned)size), 0);
    assert_true(lcm_handle_timeout(lcm, 1000) > 0);
    assert_int_equal(n_received, 1);
    assert_memory_equal(&received, &sent, sizeof sent);
    varimp_telemetry_t_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
}

static void test_decode_refuses_truncated(void **state)
{
    (void)state;
    varimp_telemetry_t m, out;
    fill(&m);
    uint8_t buf[2048];
    const int size = varimp_telemetry_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_true(size > 0);
    assert_true(varimp_telemetry_t_decode(buf, 0, size - 1, &out) < 0);
    buf[0] ^= 0xFF; /* fingerprint (type hash) no longer matches */
    assert_true(varimp_telemetry_t_decode(buf, 0, size, &out) < 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_memq_round_trip),
                                       cmocka_unit_test(test_decode_refuses_truncated)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
