/* The shm backend of the CAN link (firmware/io/can_shm.c): frames reach every other member in the order they
 * were sent and never come back to their sender; a member sees only what was sent after it opened; one that
 * is lapped counts what it lost and goes on in order; a waiting receiver wakes for a frame another process
 * sends and times out when none comes; bad names and a segment of another layout are refused. Each test uses
 * a segment of its own and removes it. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "io/can_link.h"

static char uri[64], name[48];

static int setup(void **state)
{
    (void)state;
    static int n;
    snprintf(name, sizeof name, "test-%d-%d", (int)getpid(), n++);
    snprintf(uri, sizeof uri, "shm:%s", name);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return vi_can_shm_unlink(name) == VI_OK ? 0 : -1;
}

static vi_can_frame frame(uint32_t id, uint8_t first)
{
    vi_can_frame f = {.id = id, .len = 16, .flags = VI_CAN_FLAG_FD | VI_CAN_FLAG_BRS};
    for (int i = 0; i < f.len; ++i) f.data[i] = (uint8_t)(first + i);
    return f;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void test_frames_reach_the_others_in_order_not_the_sender(void **state)
{
    (void)state;
    vi_can_link a, b, c;
    assert_int_equal(vi_can_open(&a, uri), VI_OK);
    assert_int_equal(vi_can_open(&b, uri), VI_OK);
    const vi_can_frame sent[3] = {frame(0x100, 1), frame(0x110, 2), frame(0x120, 3)};
    assert_int_equal(vi_can_send_many(&a, sent, 2), VI_OK);
    assert_int_equal(vi_can_open(&c, uri), VI_OK); /* joins now: sees only what comes after */
    assert_int_equal(vi_can_send(&b, &sent[2]), VI_OK);
    vi_can_frame got;
    for (int i = 0; i < 3; ++i) {
        assert_int_equal(vi_can_recv(&b, &got, 0), i < 2 ? 1 : 0); /* b: a's two, not its own */
        if (i < 2) assert_memory_equal(&got, &sent[i], sizeof got);
    }
    assert_int_equal(vi_can_recv(&a, &got, 0), 1);
    assert_memory_equal(&got, &sent[2], sizeof got);
    assert_int_equal(vi_can_recv(&a, &got, 0), 0);
    assert_int_equal(vi_can_recv(&c, &got, 0), 1);
    assert_memory_equal(&got, &sent[2], sizeof got);
    assert_int_equal(vi_can_recv(&c, &got, 0), 0);
    assert_int_equal(b.stats.rx_own_echo, 1);
    assert_int_equal(a.stats.rx_own_echo, 2);
    assert_int_equal(b.stats.rx_frames, 2);
    assert_true(a.shm_id != b.shm_id && b.shm_id != c.shm_id);
    assert_int_equal(vi_can_backend_of(&a), VI_CAN_SHM);
    vi_can_close(&a);
    vi_can_close(&b);
    vi_can_close(&c);
    vi_can_close(&c); /* twice: safe */
    assert_int_equal(vi_can_backend_of(&a), VI_CAN_CLOSED);
}

static void test_a_lapped_reader_counts_what_it_lost_and_goes_on_in_order(void **state)
{
    (void)state;
    vi_can_link w, r;
    assert_int_equal(vi_can_open(&w, uri), VI_OK);
    assert_int_equal(vi_can_open(&r, uri), VI_OK);
    const int total = 3 * VI_CAN_SHM_SLOTS;
    for (int i = 0; i < total; ++i) {
        vi_can_frame f = frame(0x100, 0);
        memcpy(f.data, &i, sizeof i);
        assert_int_equal(vi_can_send(&w, &f), VI_OK);
    }
    vi_can_frame got;
    int n = 0, last = -1;
    while (vi_can_recv(&r, &got, 0) == 1) {
        int i;
        memcpy(&i, got.data, sizeof i);
        assert_true(i > last);
        last = i;
        ++n;
    }
    assert_int_equal(last, total - 1);
    assert_true(n > 0 && n <= VI_CAN_SHM_SLOTS);
    assert_int_equal((int)r.stats.rx_lost + n, total);
    vi_can_close(&w);
    vi_can_close(&r);
}

static void test_a_waiting_receiver_wakes_for_another_process_and_times_out(void **state)
{
    (void)state;
    vi_can_link r;
    assert_int_equal(vi_can_open(&r, uri), VI_OK);
    vi_can_frame got;
    double t0 = now_s();
    assert_int_equal(vi_can_recv(&r, &got, 30000), 0);
    assert_true(now_s() - t0 >= 0.029);
    t0 = now_s(); /* a short timeout still sleeps (a whole ms), a real-time loop does not spin */
    assert_int_equal(vi_can_recv(&r, &got, 5), 0);
    assert_true(now_s() - t0 >= 0.0009);
    int64_t spent_us = 30000; /* a budget that runs out is 0, and stays 0 without a wait */
    assert_int_equal(vi_can_recv_within(&r, &got, &spent_us), 0);
    assert_int_equal(spent_us, 0);
    t0 = now_s();
    assert_int_equal(vi_can_recv_within(&r, &got, &spent_us), 0);
    assert_int_equal(spent_us, 0);
    assert_true(now_s() - t0 < 0.02);
    const pid_t child = fork();
    assert_true(child >= 0);
    if (child == 0) { /* another process on the same bus, 50 ms later */
        vi_can_link w;
        if (vi_can_open(&w, uri) != VI_OK) _exit(3);
        const struct timespec ts = {0, 50000000L};
        nanosleep(&ts, NULL);
        const vi_can_frame f = frame(0x120, 9);
        _exit(vi_can_send(&w, &f) == VI_OK ? 0 : 4);
    }
    t0 = now_s();
    int64_t left_us = 5000000;
    assert_int_equal(vi_can_recv_within(&r, &got, &left_us), 1); /* sleeps in the futex until it comes */
    const double waited = now_s() - t0;
    const vi_can_frame want = frame(0x120, 9);
    assert_memory_equal(&got, &want, sizeof got);
    assert_true(waited >= 0.03 && waited < 4.0);
    /* what is left of the budget: what it was less the wait (within the two clock reads around it) */
    assert_true(left_us > 0 && left_us <= 5000000 - (int64_t)(1e6 * waited) + 1000);
    assert_true(left_us >= 5000000 - (int64_t)(1e6 * waited) - 1000);
    int status;
    assert_int_equal(waitpid(child, &status, 0), child);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    vi_can_close(&r);
}

static void test_bad_names_and_foreign_segments_are_refused(void **state)
{
    (void)state;
    static const char *const bad[] = {"shm:", "shm:a/b", "shm:.hidden", "shm:sp ace",
                                      "shm:0123456789012345678901234567890123456789012345678"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        vi_can_link link;
        assert_int_equal(vi_can_open(&link, bad[i]), VI_E_ARG);
        assert_int_equal(link.rx_fd, -1);
    }
    /* a segment of the name that is not our ring (the wrong size, then the right size without the magic) */
    char path[80];
    snprintf(path, sizeof path, "/varimp-can-%s", name);
    int fd = shm_open(path, O_RDWR | O_CREAT | O_EXCL, 0600);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, "not a ring", 10), 10);
    vi_can_link link;
    errno = 0;
    assert_int_equal(vi_can_open(&link, uri), VI_E_SYS);
    assert_int_equal(errno, EPROTO);
    assert_int_equal(link.rx_fd, -1);
    vi_can_link good; /* the size a ring has, from a ring opened under another name */
    char other[64];
    snprintf(other, sizeof other, "shm:%s-x", name);
    assert_int_equal(vi_can_open(&good, other), VI_OK);
    struct stat st;
    assert_int_equal(fstat(good.rx_fd, &st), 0);
    vi_can_close(&good);
    assert_int_equal(vi_can_shm_unlink(other + 4), VI_OK);
    assert_int_equal(ftruncate(fd, st.st_size), 0);
    close(fd);
    assert_int_equal(vi_can_open(&link, uri), VI_E_SYS); /* zeros: no magic (after waiting 1 s for one) */
    assert_int_equal(errno, EPROTO);
    assert_int_equal(vi_can_shm_unlink("a/b"), VI_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_frames_reach_the_others_in_order_not_the_sender, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_lapped_reader_counts_what_it_lost_and_goes_on_in_order, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_waiting_receiver_wakes_for_another_process_and_times_out, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(test_bad_names_and_foreign_segments_are_refused, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
