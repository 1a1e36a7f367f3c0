/* Test peer: publishes N telemetry messages whose fields follow from seq (see tests/bus/test_lcm_udpm.py),
 * over the LCM URL given (or LCM_DEFAULT_URL), one every period. */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <lcm/lcm.h>

#include "varimp_telemetry_t.h"

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: lcm_telemetry_pub URL COUNT PERIOD_US   (URL '' means LCM_DEFAULT_URL)\n");
        return 2;
    }
    lcm_t *lcm = lcm_create(argv[1][0] ? argv[1] : NULL);
    if (!lcm) {
        fprintf(stderr, "lcm_telemetry_pub: lcm_create(%s) failed (no multicast route?)\n", argv[1]);
        return 1;
    }
    const long count = strtol(argv[2], NULL, 10), period_us = strtol(argv[3], NULL, 10);
    uint8_t buf[2048];
    for (long k = 0; k < count; ++k) {
        varimp_telemetry_t m = {0};
        m.seq = k;
        m.utime_us = 1000 * k;
        m.plant_step = k - 1;
        m.fault_bits = (int32_t)(k * 3);
        for (int i = 0; i < 7; ++i) m.q_rad[i] = 0.001 * (double)k + 0.1 * i;
        m.O_quat_EE[0] = 1.0;
        m.tank_energy_J = 0.5 + 0.001 * (double)k;
        m.step_time_us = (float)k * 0.25f;
        const int size = varimp_telemetry_t_encode(buf, 0, (int)sizeof buf, &m);
        if (size < 0 || lcm_publish(lcm, "VARIMP_TELEMETRY", buf, (unsigned)size) != 0) {
            fprintf(stderr, "lcm_telemetry_pub: publish %ld failed\n", k);
            lcm_destroy(lcm);
            return 1;
        }
        const struct timespec ts = {period_us / 1000000, (period_us % 1000000) * 1000};
        nanosleep(&ts, NULL);
    }
    lcm_destroy(lcm);
    return 0;
}
