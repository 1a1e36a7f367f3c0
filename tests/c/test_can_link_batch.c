/* The CAN link's batches on a real bus (run by tests/bus/test_can_link.py inside tests/run_isolated.sh, with
 * the URI in VARIMP_TEST_CAN_URI): vi_can_send_many sends its frames in order and nothing when one is
 * invalid; a receive hands out more frames than one read takes (VI_CAN_BATCH) in order, skips and counts a
 * malformed one between them, a receiver that spins takes the same frames, and a wait's budget is kept across
 * calls (vi_can_recv_within), also when the wait sleeps in the read (wait_in_read, lock-step). On udpmc our own
 * datagrams never come back to us (the kernel filter: rx_own_echo stays 0). */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>
#include <linux/can.h>

#include "common/vi_error.h"
#include "io/can_link.h"

static const char *uri(void) { return getenv("VARIMP_TEST_CAN_URI"); }

static vi_can_frame frame(uint32_t id, uint8_t tag)
{
    vi_can_frame f = {.id = id, .len = 8, .flags = 0};
    for (int i = 0; i < 8; ++i) f.data[i] = (uint8_t)(tag + i);
    return f;
}

typedef struct {
    vi_can_link tx, rx;
} pair;

static int open_pair(void **state)
{
    static pair p;
    if (vi_can_open(&p.tx, uri()) != VI_OK || vi_can_open(&p.rx, uri()) != VI_OK) return -1;
    *state = &p;
    return 0;
}

static int close_pair(void **state)
{
    pair *p = *state;
    vi_can_close(&p->tx);
    vi_can_close(&p->rx);
    return 0;
}

/* what rx receives within timeout_us per frame, into got[max]; returns the count */
static int drain(vi_can_link *rx, vi_can_frame *got, int max, int64_t timeout_us)
{
    int n = 0;
    while (n < max && vi_can_recv(rx, &got[n], timeout_us) == 1) n++;
    return n;
}

static void test_a_batch_arrives_in_order_beyond_one_read(void **state)
{
    pair *p = *state;
    enum { kFrames = 3 * VI_CAN_BATCH - 1 };
    vi_can_frame sent[kFrames];
    for (int i = 0; i < kFrames; ++i) sent[i] = frame(0x100 + (uint32_t)i, (uint8_t)(3 * i));
    for (int i = 0; i < kFrames; i += VI_CAN_BATCH) {
        const int n = kFrames - i < VI_CAN_BATCH ? kFrames - i : VI_CAN_BATCH;
        assert_int_equal(vi_can_send_many(&p->tx, &sent[i], n), VI_OK);
    }
    vi_can_frame got[kFrames + 1];
    assert_int_equal(drain(&p->rx, got, kFrames + 1, 200000), kFrames);
    for (int i = 0; i < kFrames; ++i) {
        assert_int_equal(got[i].id, sent[i].id);
        assert_memory_equal(got[i].data, sent[i].data, 8);
    }
    assert_int_equal(p->tx.stats.tx_frames, kFrames);
    assert_int_equal(p->rx.stats.rx_frames, kFrames);
    /* the sender hears none of its own frames */
    vi_can_frame echo;
    assert_int_equal(vi_can_recv(&p->tx, &echo, 50000), 0);
    assert_int_equal(p->tx.stats.rx_own_echo, 0);
}

static void test_an_invalid_frame_sends_nothing(void **state)
{
    pair *p = *state;
    vi_can_frame batch[3] = {frame(0x200, 1), frame(0x201, 2), frame(0x202, 3)};
    batch[1].len = 9; /* no classic frame has 9 bytes */
    assert_int_equal(vi_can_send_many(&p->tx, batch, 3), VI_E_MALFORMED);
    assert_int_equal(vi_can_send_many(&p->tx, batch, 0), VI_E_ARG);
    assert_int_equal(vi_can_send_many(&p->tx, batch, VI_CAN_BATCH + 1), VI_E_ARG);
    vi_can_frame got;
    assert_int_equal(vi_can_recv(&p->rx, &got, 100000), 0);
}

/* What the link cannot hand out, between two frames, is skipped and counted: on udpmc a datagram that is no
 * frame (rx_malformed), on socketcan a remote frame, which the kernel lets through (rx_unsupported) */
static void test_a_malformed_datagram_between_frames_is_skipped(void **state)
{
    pair *p = *state;
    const int udpmc = vi_can_backend_of(&p->rx) == VI_CAN_UDPMC;
    const vi_can_frame a = frame(0x300, 10), b = frame(0x301, 20);
    assert_int_equal(vi_can_send(&p->tx, &a), VI_OK);
    if (udpmc) {
        static const uint8_t junk[] = {0xc1, 0x00, 0x01};
        assert_int_equal(send(p->tx.tx_fd, junk, sizeof junk, 0), (ssize_t)sizeof junk);
    } else {
        const struct can_frame remote = {.can_id = 0x302 | CAN_RTR_FLAG, .can_dlc = 8};
        assert_int_equal(write(p->tx.rx_fd, &remote, sizeof remote), (ssize_t)sizeof remote);
    }
    assert_int_equal(vi_can_send(&p->tx, &b), VI_OK);
    usleep(20000); /* all three queued: one read takes them together */
    vi_can_frame got[3];
    assert_int_equal(drain(&p->rx, got, 3, 100000), 2);
    assert_int_equal(got[0].id, a.id);
    assert_int_equal(got[1].id, b.id);
    assert_int_equal(udpmc ? p->rx.stats.rx_malformed : p->rx.stats.rx_unsupported, 1);
}

static void test_a_spinning_receiver_takes_the_same_frames(void **state)
{
    pair *p = *state;
    p->rx.spin_us = 200;
    vi_can_frame sent[4] = {frame(0x400, 0), frame(0x401, 1), frame(0x402, 2), frame(0x403, 3)};
    assert_int_equal(vi_can_send_many(&p->tx, sent, 4), VI_OK);
    vi_can_frame got[5];
    assert_int_equal(drain(&p->rx, got, 5, 100000), 4);
    for (int i = 0; i < 4; ++i) assert_int_equal(got[i].id, sent[i].id);
    p->rx.spin_us = 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* vi_can_recv_within keeps one budget across calls: a frame already there leaves nearly all of it, a wait that
 * brings nothing spends it (0 left, after at least that long), and on udpmc a datagram that is no frame does not
 * start the wait over (it ends within the budget, not a budget after the junk) */
static void budget_checks(pair *p);

static void test_a_wait_budget_is_kept_across_calls(void **state) { budget_checks(*state); }

/* the same with the receiver's socket above FD_SETSIZE, where select cannot take it: the poll and clock path */
static void test_a_wait_budget_is_kept_for_a_high_descriptor(void **state)
{
    pair *p = *state;
    struct rlimit lim;
    assert_int_equal(getrlimit(RLIMIT_NOFILE, &lim), 0);
    const int high = FD_SETSIZE + 100;
    if (lim.rlim_cur <= (rlim_t)high) {
        lim.rlim_cur = lim.rlim_max;
        if (lim.rlim_cur <= (rlim_t)high || setrlimit(RLIMIT_NOFILE, &lim) != 0) skip();
    }
    assert_int_equal(dup2(p->rx.rx_fd, high), high);
    close(p->rx.rx_fd);
    p->rx.rx_fd = high;
    budget_checks(p);
}

static void budget_checks(pair *p)
{
    const vi_can_frame a = frame(0x500, 1);
    assert_int_equal(vi_can_send(&p->tx, &a), VI_OK);
    vi_can_frame got;
    int64_t left_us = 2000000;
    assert_int_equal(vi_can_recv_within(&p->rx, &got, &left_us), 1);
    assert_int_equal(got.id, a.id);
    assert_true(left_us > 1000000 && left_us <= 2000000);
    double t0 = now_s(); /* a short timeout still sleeps (a whole ms), a real-time loop does not spin */
    assert_int_equal(vi_can_recv(&p->rx, &got, 5), 0);
    assert_true(now_s() - t0 >= 0.0009);
    left_us = 100000;
    t0 = now_s();
    assert_int_equal(vi_can_recv_within(&p->rx, &got, &left_us), 0);
    assert_int_equal(left_us, 0);
    assert_true(now_s() - t0 >= 0.099);
    if (vi_can_backend_of(&p->rx) != VI_CAN_UDPMC) return;
    static const uint8_t junk[] = {0xc1, 0x00, 0x01};
    left_us = 300000;
    t0 = now_s();
    assert_int_equal(send(p->tx.tx_fd, junk, sizeof junk, 0), (ssize_t)sizeof junk);
    assert_int_equal(vi_can_recv_within(&p->rx, &got, &left_us), 0);
    const double waited = now_s() - t0;
    assert_int_equal(left_us, 0);
    assert_true(waited >= 0.299 && waited < 0.59);
    assert_int_equal(p->rx.stats.rx_malformed, 1);
}

/* A lock-step wait that sleeps in the read itself (wait_in_read: one system call, not select and then the
 * read). The read's timeout is counted in the kernel's ticks, so a wait with nothing may end a tick early
 * (<= 10 ms at HZ >= 100). Checked: a wait with nothing spends its budget; on udpmc a junk datagram does not
 * start it over; a frame another process sends 50 ms into a 2 s wait ends it, and what is left is the budget
 * less the wait (Linux writes the rest of recvmmsg's timeout back); the read's timeout is set by the longest
 * wait, and a shorter rest of a budget waits in select, to the microsecond, without setting it again. */
static void test_a_wait_in_the_read_keeps_the_budget(void **state)
{
    static const double tick_s = 0.010;
    pair *p = *state;
    p->rx.wait_in_read = 1;
    vi_can_frame got;
    int64_t left_us = 100000;
    double t0 = now_s();
    assert_int_equal(vi_can_recv_within(&p->rx, &got, &left_us), 0);
    double waited = now_s() - t0;
    assert_int_equal(left_us, 0);
    assert_true(waited >= 0.1 - tick_s && waited < 0.19);
    assert_int_equal(p->rx.rx_timeout_us, 100000);

    if (vi_can_backend_of(&p->rx) == VI_CAN_UDPMC) {
        static const uint8_t junk[] = {0xc1, 0x00, 0x01};
        left_us = 100000;
        t0 = now_s();
        assert_int_equal(send(p->tx.tx_fd, junk, sizeof junk, 0), (ssize_t)sizeof junk);
        assert_int_equal(vi_can_recv_within(&p->rx, &got, &left_us), 0);
        waited = now_s() - t0;
        assert_int_equal(left_us, 0);
        assert_true(waited >= 0.1 - tick_s && waited < 0.19);
        assert_int_equal(p->rx.stats.rx_malformed, 1);
    }

    const vi_can_frame late = frame(0x501, 2);
    const pid_t child = fork();
    assert_true(child >= 0);
    if (child == 0) {
        usleep(50000);
        _exit(vi_can_send(&p->tx, &late) == VI_OK ? 0 : 1);
    }
    t0 = now_s(); /* after the fork, which takes milliseconds in UML: the wait itself */
    left_us = 2000000;
    assert_int_equal(vi_can_recv_within(&p->rx, &got, &left_us), 1);
    const double waited_us = 1e6 * (now_s() - t0);
    int status = -1;
    assert_int_equal(waitpid(child, &status, 0), child);
    assert_int_equal(status, 0);
    assert_int_equal(got.id, late.id);
    assert_true(waited_us >= 40000 && waited_us < 1000000);
    const double spent_us = (double)(2000000 - left_us);
    assert_true(spent_us <= waited_us + 1000 && spent_us >= waited_us - 5000);
    assert_int_equal(p->rx.rx_timeout_us, 2000000);

    left_us = 20000;
    t0 = now_s();
    assert_int_equal(vi_can_recv_within(&p->rx, &got, &left_us), 0);
    assert_int_equal(left_us, 0);
    assert_true(now_s() - t0 >= 0.0199);
    assert_int_equal(p->rx.rx_timeout_us, 2000000);

    const vi_can_frame queued = frame(0x502, 3); /* a frame already there is read at once */
    assert_int_equal(vi_can_send(&p->tx, &queued), VI_OK);
    usleep(5000);
    left_us = 2000000;
    assert_int_equal(vi_can_recv_within(&p->rx, &got, &left_us), 1);
    assert_int_equal(got.id, queued.id);
    assert_true(left_us > 1000000 && left_us <= 2000000);
}

static void on_alarm(int sig) { (void)sig; }

/* what `wait` returns when SIGALRM (a handler with SA_RESTART, as std::signal installs) comes 100 ms into it,
 * and how long it took [s] */
static double interrupted_after(vi_can_link *rx, int64_t wait_us, int *got_rc)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_alarm;
    sa.sa_flags = SA_RESTART;
    assert_int_equal(sigaction(SIGALRM, &sa, NULL), 0);
    const struct itimerval in_100ms = {.it_interval = {0, 0}, .it_value = {0, 100000}};
    vi_can_frame got;
    const double t0 = now_s();
    assert_int_equal(setitimer(ITIMER_REAL, &in_100ms, NULL), 0);
    int64_t left_us = wait_us;
    *got_rc = vi_can_recv_within(rx, &got, &left_us);
    const double took = now_s() - t0;
    signal(SIGALRM, SIG_DFL);
    return took;
}

/* A signal ends a wait that sleeps in the read, as it ends one in select (a program's SIGTERM ends its loop):
 * a 2 s wait (SO_RCVTIMEO set: the read is never restarted) and one without limit (in select) */
static void test_a_signal_ends_a_wait_in_the_read(void **state)
{
    pair *p = *state;
    p->rx.wait_in_read = 1;
    int rc = -1;
    double took = interrupted_after(&p->rx, 2000000, &rc);
    assert_int_equal(rc, 0);
    assert_true(took >= 0.09 && took < 1.0);
    assert_int_equal(p->rx.rx_timeout_us, 2000000);
    took = interrupted_after(&p->rx, -1, &rc);
    assert_int_equal(rc, 0);
    assert_true(took >= 0.09 && took < 1.0);
}

int main(void)
{
    if (!uri()) {
        fprintf(stderr, "test_can_link_batch: set VARIMP_TEST_CAN_URI (run it through tests/run_isolated.sh)\n");
        return 2;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_a_batch_arrives_in_order_beyond_one_read, open_pair, close_pair),
        cmocka_unit_test_setup_teardown(test_an_invalid_frame_sends_nothing, open_pair, close_pair),
        cmocka_unit_test_setup_teardown(test_a_malformed_datagram_between_frames_is_skipped, open_pair, close_pair),
        cmocka_unit_test_setup_teardown(test_a_spinning_receiver_takes_the_same_frames, open_pair, close_pair),
        cmocka_unit_test_setup_teardown(test_a_wait_budget_is_kept_across_calls, open_pair, close_pair),
        cmocka_unit_test_setup_teardown(test_a_wait_budget_is_kept_for_a_high_descriptor, open_pair, close_pair),
        cmocka_unit_test_setup_teardown(test_a_wait_in_the_read_keeps_the_budget, open_pair, close_pair),
        cmocka_unit_test_setup_teardown(test_a_signal_ends_a_wait_in_the_read, open_pair, close_pair),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
