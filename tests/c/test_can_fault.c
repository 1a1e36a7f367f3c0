/* The link's fault model (io/can_fault.h) by hand and by counting: the options and their errors, a loss rate and
 * its bursts within binomial bounds, the same faults for the same seed, ISO 11898's error counting to bus-off and
 * the recovery, reordering, and delay by the clock. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "io/can_fault.h"

static vi_can_fault model(const char *options)
{
    vi_can_fault_params p;
    char why[256];
    assert_int_equal(vi_can_fault_parse(options, &p, why, sizeof why), VI_OK);
    vi_can_fault m;
    vi_can_fault_init(&m, &p);
    return m;
}

/* a frame of this ID, its bytes 3.. a new value each call (never a repeat) */
static vi_can_frame frame(uint32_t id)
{
    static uint32_t seq;
    vi_can_frame f = {.id = id, .len = 8, .flags = 0, .data = {0}};
    seq++;
    memcpy(&f.data[3], &seq, sizeof seq);
    return f;
}

static void test_options_and_their_errors(void **state)
{
    (void)state;
    vi_can_fault_params p;
    char why[256];
    assert_int_equal(vi_can_fault_parse("drop=0.1,burst=4,corrupt=0.01,seed=9,clock=steps", &p, why, sizeof why),
                     VI_OK);
    assert_true(p.drop == 0.1 && p.burst == 4 && p.corrupt == 0.01 && p.seed == 9 && p.clock_steps == 1);
    assert_float_equal(p.busoff_ms, 1.408, 1e-12); /* 128 x 11 bits at 1 Mbit/s */
    assert_int_equal(vi_can_fault_parse("drop=1.5", &p, why, sizeof why), VI_E_ARG);
    assert_non_null(strstr(why, "drop must be a number in [0, 1], got '1.5'"));
    assert_int_equal(vi_can_fault_parse("lose=0.1", &p, why, sizeof why), VI_E_ARG);
    assert_non_null(strstr(why, "'lose' is no option"));
    assert_int_equal(vi_can_fault_parse("delay_ms=abc", &p, why, sizeof why), VI_E_ARG);
    assert_int_equal(vi_can_fault_parse("clock=sometimes", &p, why, sizeof why), VI_E_ARG);
}

/* n frames one at a time; the number of lost ones and the mean length of their runs */
static void losses(vi_can_fault *m, int n, int *lost, double *mean_run)
{
    int runs = 0, in_run = 0;
    *lost = 0;
    for (int i = 0; i < n; ++i) {
        const vi_can_frame f = frame(0x100);
        vi_can_frame out[3];
        int k = 0;
        vi_can_fault_apply(m, (double)i, &f, 1, out, 3, &k);
        if (k == 0) {
            ++*lost;
            if (!in_run) runs++;
        }
        in_run = k == 0;
    }
    *mean_run = runs ? (double)*lost / runs : 0.0;
}

static void test_a_loss_rate_and_its_bursts(void **state)
{
    (void)state;
    const int n = 100000;
    int lost;
    double run;
    vi_can_fault m = model("drop=0.2,seed=3");
    losses(&m, n, &lost, &run);
    /* binomial: sd = sqrt(n p (1 - p)) = 126.5 frames; 5 sd */
    assert_true(fabs(lost - 0.2 * n) < 5 * sqrt(n * 0.2 * 0.8));
    assert_true(fabs(run - 1.25) < 0.05); /* independent losses: runs of mean 1 / (1 - p) */
    assert_int_equal(m.stats.dropped, (uint64_t)lost);
    m = model("drop=0.2,burst=5,seed=3");
    losses(&m, n, &lost, &run);
    assert_true(fabs(lost - 0.2 * n) < 0.02 * n); /* runs of 5 are correlated: a looser bound */
    assert_true(fabs(run - 5.0) < 0.3);
}

static void test_the_same_seed_gives_the_same_faults(void **state)
{
    (void)state;
    vi_can_fault a = model("drop=0.1,corrupt=0.05,reorder=0.05,seed=11,clock=steps");
    vi_can_fault b = model("drop=0.1,corrupt=0.05,reorder=0.05,seed=11,clock=steps");
    vi_can_fault c = model("drop=0.1,corrupt=0.05,reorder=0.05,seed=12,clock=steps");
    int differ = 0;
    for (int i = 0; i < 2000; ++i) {
        const vi_can_frame in[2] = {frame(0x100 + (uint32_t)(i % 7)), frame(0x300)};
        vi_can_frame oa[4], ob[4], oc[4];
        int na, nb, nc;
        vi_can_fault_apply(&a, 0, in, 2, oa, 4, &na);
        vi_can_fault_apply(&b, 0, in, 2, ob, 4, &nb);
        vi_can_fault_apply(&c, 0, in, 2, oc, 4, &nc);
        assert_int_equal(na, nb);
        assert_memory_equal(oa, ob, sizeof oa[0] * (size_t)na);
        differ += na != nc || memcmp(oa, oc, sizeof oa[0] * (size_t)na) != 0;
    }
    assert_memory_equal(&a.stats, &b.stats, sizeof a.stats);
    assert_true(differ > 100);
}

static void test_bit_errors_count_to_bus_off_and_it_recovers(void **state)
{
    (void)state;
    /* every transmission is hit (corrupt 1): +8 per error from 0, so the 32nd error of the first frame reaches
     * 256; then 5 batches (1 ms each, clock = steps) are silent, and the node sends again with its counter at 0 */
    vi_can_fault m = model("corrupt=1,busoff_ms=5,clock=steps,seed=1");
    vi_can_frame f = frame(0x110);
    vi_can_frame out[3];
    int k = -1;
    f = frame(0x110), vi_can_fault_apply(&m, 0, &f, 1, out, 3, &k); /* batch 1 (t = 1 ms): bus-off until 6 ms */
    assert_int_equal(k, 0);
    assert_int_equal(m.stats.busoff, 1);
    assert_int_equal(m.stats.errors, 32);
    assert_int_equal(m.stats.tec_max, 256);
    for (int batch = 2; batch <= 5; ++batch) {
        f = frame(0x110), vi_can_fault_apply(&m, 0, &f, 1, out, 3, &k);
        assert_int_equal(k, 0);
    }
    assert_int_equal(m.stats.busoff_dropped, 5); /* the first frame and the 4 that came while bus-off */
    assert_int_equal(m.tec, 256);
    f = frame(0x110), vi_can_fault_apply(&m, 0, &f, 1, out, 3, &k); /* t = 6 ms: recovered, counting from 0 again */
    assert_int_equal(m.stats.errors, 64);
    assert_int_equal(m.stats.busoff, 2);
    /* and without errors the counter falls by one per frame sent */
    vi_can_fault q = model("corrupt=0.0");
    q.tec = 10;
    vi_can_fault_apply(&q, 0, &f, 1, out, 3, &k);
    assert_int_equal(k, 1);
    assert_int_equal(q.tec, 9);
}

static void test_a_frame_repeated_unchanged_passes_and_draws_nothing(void **state)
{
    (void)state;
    /* the plant's first state, again and again until a controller answers: it meets no fault and moves no draw */
    vi_can_fault a = model("drop=0.5,seed=4"), b = model("drop=0.5,seed=4");
    vi_can_frame first = frame(0x100), out[3];
    int k = 0;
    for (int i = 0; i < 7; ++i) {
        first.data[2] = (uint8_t)i; /* only the counter differs */
        vi_can_fault_apply(&a, 0, &first, 1, out, 3, &k);
    }
    vi_can_fault_apply(&b, 0, &first, 1, out, 3, &k);
    assert_int_equal(a.stats.repeats, 6);
    for (int i = 0; i < 200; ++i) { /* then the two streams are the same */
        const vi_can_frame f = frame(0x100);
        int ka, kb;
        vi_can_fault_apply(&a, 0, &f, 1, out, 3, &ka);
        vi_can_fault_apply(&b, 0, &f, 1, out, 3, &kb);
        assert_int_equal(ka, kb);
    }
}

static void test_reordering_swaps_a_frame_with_the_next(void **state)
{
    (void)state;
    vi_can_fault m = model("reorder=1");
    const vi_can_frame in[4] = {frame(1), frame(2), frame(3), frame(4)};
    vi_can_frame out[6];
    int k = 0;
    vi_can_fault_apply(&m, 0, in, 4, out, 6, &k);
    assert_int_equal(k, 4);
    const uint32_t want[4] = {2, 1, 4, 3};
    for (int i = 0; i < 4; ++i) assert_int_equal(out[i].id, want[i]);
    assert_int_equal(m.stats.reordered, 2);
}

static void test_a_delay_holds_frames_by_the_clock(void **state)
{
    (void)state;
    vi_can_fault m = model("delay_ms=2");
    const vi_can_frame in[2] = {frame(1), frame(2)};
    vi_can_frame out[4];
    int k = -1;
    vi_can_fault_apply(&m, 10.0, in, 2, out, 4, &k);
    assert_int_equal(k, 0);
    vi_can_fault_due(&m, 11.99, out, 4, &k);
    assert_int_equal(k, 0);
    vi_can_fault_due(&m, 12.0, out, 4, &k);
    assert_int_equal(k, 2);
    assert_true(out[0].id == 1 && out[1].id == 2);
    assert_int_equal(m.held, 0);
    assert_int_equal(m.stats.delayed, 2);
    /* with jitter the holds spread over [D - J, D + J] */
    vi_can_fault j = model("delay_ms=2,jitter_ms=1,seed=5");
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < 50; ++i) {
        const vi_can_frame f = frame(1);
        vi_can_fault_apply(&j, 0.0, &f, 1, out, 4, &k);
        lo = fmin(lo, j.held_due_ms[j.held - 1]);
        hi = fmax(hi, j.held_due_ms[j.held - 1]);
    }
    assert_true(lo >= 1.0 && hi <= 3.0 && hi - lo > 1.0);
    /* clock = steps: held for 2 batches of 1 ms, whatever the wall clock says when they are asked for */
    vi_can_fault s = model("delay_ms=2,clock=steps");
    const vi_can_frame first = frame(7), later = frame(8);
    vi_can_fault_apply(&s, 0.0, &first, 1, out, 4, &k); /* batch 1: due at 3 ms */
    vi_can_fault_due(&s, 1e9, out, 4, &k);
    assert_int_equal(k, 0);
    vi_can_fault_apply(&s, 0.0, &later, 1, out, 4, &k); /* batch 2 */
    vi_can_fault_due(&s, 1e9, out, 4, &k);
    assert_int_equal(k, 0);
    vi_can_fault_apply(&s, 0.0, &later, 1, out, 4, &k); /* batch 3 (a repeat: passes) */
    vi_can_fault_due(&s, 1e9, out, 4, &k);
    assert_int_equal(k, 1);
    assert_int_equal(out[0].id, 7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_options_and_their_errors),
        cmocka_unit_test(test_a_loss_rate_and_its_bursts),
        cmocka_unit_test(test_the_same_seed_gives_the_same_faults),
        cmocka_unit_test(test_bit_errors_count_to_bus_off_and_it_recovers),
        cmocka_unit_test(test_a_frame_repeated_unchanged_passes_and_draws_nothing),
        cmocka_unit_test(test_reordering_swaps_a_frame_with_the_next),
        cmocka_unit_test(test_a_delay_holds_frames_by_the_clock),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
