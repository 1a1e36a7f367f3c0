/* varimp_canprobe: send and receive varimp DBC frames through the C CAN link, for scripts and tests.
 *
 *   send: packs every DBC message (or the --messages chosen) with seeded values inside each signal's range,
 *         seals it (counter, CRC) and sends it; prints one JSON line per frame with the values packed.
 *   recv: prints {"ready": URI} once the link is open, then receives, checks ID, length, CRC and counter,
 *         and prints one JSON line per accepted frame with its decoded values ({"rejected": ...} for the
 *         others); at the end one JSON line {"stats": ...} with link and rejection counts.
 *   --auth-key FILE: authenticated frames (protocol/frame_auth.h): recv takes a frame only by its tag (and counts
 *         the tags refused); send first waits for an authentic JointState (the plant's session), then sends each
 *         frame with its tag. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/vi_args.h"
#include "common/vi_error.h"
#include "io/auth_link.h"
#include "io/can_link.h"
#include "protocol/frame_auth.h"
#include "protocol/frame_codec.h"
#include "protocol/varimp_frames.h"

static volatile sig_atomic_t running = 1;
static void on_signal(int sig)
{
    (void)sig;
    running = 0;
}

static void usage(FILE *out)
{
    fprintf(out,
            "usage: varimp_canprobe --can URI send [--count N] [--period-us US] [--seed S] [--messages A,B]\n"
            "       varimp_canprobe --can URI recv [--count N] [--timeout-ms MS]      varimp_canprobe --version\n"
            "       (either with [--auth-key FILE])\n"
            "  --can URI        %s\n"
            "  --auth-key FILE  authenticated frames: recv takes a frame only by its tag; send waits for an\n"
            "                   authentic JointState (the plant's session, within --timeout-ms), then sends\n"
            "                   each frame with its tag\n"
            "  send             send N rounds (default 1) of the chosen DBC messages (default all), one every\n"
            "                   --period-us microseconds (default 1000); values seeded by --seed (default 1)\n"
            "  recv             receive until N frames are accepted (default: until --timeout-ms passes)\n"
            "  --timeout-ms MS  recv gives up after MS milliseconds in all (default 5000)\n"
            "Output: JSON lines. Exit status 0 on success, 1 on a link error, 2 on bad arguments.\n",
            vi_can_uri_help());
}

/* xorshift64*: reproducible values without libc's rand state */
static uint64_t rng_state;
static double rng_uniform(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 0x2545F4914F6CDD1DULL) >> 11) * (1.0 / 9007199254740992.0);
}

static void print_values(const vi_dbc_message *m, const double *v)
{
    printf("\"values\": {");
    for (int i = 0; i < m->n_signals; ++i) printf("%s\"%s\": %.17g", i ? ", " : "", m->signals[i].name, v[i]);
    printf("}");
}

static void print_frame_head(const vi_dbc_message *m, const vi_can_frame *f)
{
    printf("{\"name\": \"%s\", \"id\": %u, \"len\": %u, \"fd\": %d, \"counter\": %u, \"data\": \"", m->name, f->id,
           f->len, (f->flags & VI_CAN_FLAG_FD) ? 1 : 0, vi_frame_counter(f));
    for (unsigned i = 0; i < f->len; ++i) printf("%02x", f->data[i]);
    printf("\", ");
}

static int selected(const char *list, const char *name)
{
    if (!list) return 1;
    const size_t n = strlen(name);
    for (const char *p = list; (p = strstr(p, name)) != NULL; p += n)
        if ((p == list || p[-1] == ',') && (p[n] == ',' || p[n] == '\0')) return 1;
    return 0;
}

static void sleep_until(struct timespec *t, long period_us)
{
    t->tv_nsec += period_us * 1000L;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec++;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, t, NULL) == EINTR && running) {}
}

static vi_frame_auth auth; /* --auth-key: the key's context */
static int with_auth;

/* --auth-key send: the plant's session from the first authentic JointState, within timeout_ms */
static int wait_session(vi_can_link *link, long timeout_ms)
{
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    rx.auth = &auth;
    int64_t left_us = (int64_t)timeout_ms * 1000;
    while (running && !auth.has_session && left_us > 0) {
        vi_can_frame f;
        const vi_dbc_message *m;
        double v[VI_DBC_MAX_SIGNALS];
        const int got = vi_can_recv_within(link, &f, &left_us);
        if (got < 0) return 1;
        if (got == 1) (void)vi_frame_accept(&rx, &f, &m, v);
    }
    if (auth.has_session) return 0;
    fprintf(stderr,
            "varimp_canprobe: no authentic JointState within %ld ms: is varimp_plant running with the same "
            "--auth-key?\n",
            timeout_ms);
    return 1;
}

static int do_send(vi_can_link *link, long count, long period_us, const char *messages)
{
    uint8_t counters[VI_FRAME_MAX_MESSAGES] = {0};
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    for (long round = 0; round < count && running; ++round) {
        for (size_t k = 0; k < vi_dbc_message_count; ++k) {
            const vi_dbc_message *m = &vi_dbc_messages[k];
            if (!selected(messages, m->name) || (with_auth && m->id == VI_AUTH_TAG_ID)) continue; /* tags: sealed */
            double v[VI_DBC_MAX_SIGNALS];
            for (int i = 0; i < m->n_signals; ++i) {
                const vi_dbc_signal *s = &m->signals[i];
                v[i] = s->minimum + (s->maximum - s->minimum) * rng_uniform();
                if (s->scale == 1.0 && s->offset == 0.0) v[i] = floor(v[i]); /* integer signals */
            }
            vi_can_frame f;
            int rc = vi_frame_pack(m, v, counters[k], &f);
            if (rc != VI_OK) {
                fprintf(stderr, "varimp_canprobe: packing %s: %s\n", m->name, vi_strerror(rc));
                return 1;
            }
            v[0] = (double)(f.data[0] | (f.data[1] << 8));
            v[1] = counters[k]++;
            rc = vi_can_send_sealed(link, with_auth ? &auth : NULL, &f, 1);
            if (rc != VI_OK) {
                fprintf(stderr, "varimp_canprobe: sending %s on %s: %s (%s)\n", m->name, link->uri, vi_strerror(rc),
                        rc == VI_E_SYS ? strerror(errno) : "frame refused");
                return 1;
            }
            print_frame_head(m, &f);
            print_values(m, v);
            printf("}\n");
        }
        fflush(stdout);
        if (period_us > 0) sleep_until(&t, period_us);
    }
    return 0;
}

static int do_recv(vi_can_link *link, long count, long timeout_ms)
{
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    rx.auth = with_auth ? &auth : NULL;
    struct timespec start, now;
    clock_gettime(CLOCK_MONOTONIC, &start);
    char uri[512];
    printf("{\"ready\": \"%s\"}\n",
           vi_json_escape(uri, sizeof uri, link->uri)); /* the link is open: peers may send now */
    fflush(stdout);
    int status = 0;
    while (running && (count <= 0 || (long)rx.stats.accepted < count)) {
        clock_gettime(CLOCK_MONOTONIC, &now);
        const int64_t elapsed_us = (int64_t)(now.tv_sec - start.tv_sec) * 1000000 +
                                   (now.tv_nsec - start.tv_nsec) / 1000;
        const int64_t left_us = timeout_ms * 1000 - elapsed_us;
        if (left_us <= 0) break;
        vi_can_frame f;
        const int got = vi_can_recv(link, &f, left_us);
        if (got < 0) {
            fprintf(stderr, "varimp_canprobe: receiving on %s: %s (%s)\n", link->uri, vi_strerror(got),
                    strerror(errno));
            status = 1;
            break;
        }
        if (got == 0) continue;
        const vi_dbc_message *m;
        double v[VI_DBC_MAX_SIGNALS];
        const int rc = vi_frame_accept(&rx, &f, &m, v);
        if (rc == VI_E_PENDING) continue;                                           /* held for its tag */
        if (rc == VI_OK && m->id != f.id) f = rx.auth->held[m - vi_dbc_messages].f; /* the frame its tag took */
        if (rc != VI_OK) {
            printf("{\"rejected\": \"%s\", \"id\": %u, \"len\": %u}\n", vi_strerror(rc), f.id, f.len);
            continue;
        }
        print_frame_head(m, &f);
        print_values(m, v);
        printf("}\n");
        fflush(stdout);
    }
    const vi_frame_rx_stats *s = &rx.stats;
    const vi_can_link_stats *l = &link->stats;
    printf("{\"stats\": {\"accepted\": %llu, \"unknown_id\": %llu, \"bad_length\": %llu, \"bad_crc\": %llu, "
           "\"bad_counter\": %llu, \"lost\": %llu, \"bad_auth\": %llu, \"link\": {\"rx_frames\": %llu, "
           "\"rx_malformed\": %llu, "
           "\"rx_unsupported\": %llu, \"rx_own_echo\": %llu, \"tx_frames\": %llu}}}\n",
           (unsigned long long)s->accepted, (unsigned long long)s->unknown_id, (unsigned long long)s->bad_length,
           (unsigned long long)s->bad_crc, (unsigned long long)s->bad_counter, (unsigned long long)s->lost,
           (unsigned long long)s->bad_auth, (unsigned long long)l->rx_frames, (unsigned long long)l->rx_malformed,
           (unsigned long long)l->rx_unsupported, (unsigned long long)l->rx_own_echo, (unsigned long long)l->tx_frames);
    return status;
}

int main(int argc, char **argv)
{
    static const struct option options[] = {
        {"can", required_argument, NULL, 'c'},       {"count", required_argument, NULL, 'n'},
        {"period-us", required_argument, NULL, 'p'}, {"seed", required_argument, NULL, 's'},
        {"messages", required_argument, NULL, 'm'},  {"timeout-ms", required_argument, NULL, 't'},
        {"auth-key", required_argument, NULL, 'A'},  {"help", no_argument, NULL, 'h'},
        {"version", no_argument, NULL, 'V'},         {NULL, 0, NULL, 0}};
    const char *uri = NULL, *messages = NULL, *key = NULL;
    long count = -1, period_us = 1000, seed = 1, timeout_ms = 5000;
    int c;
    while ((c = getopt_long(argc, argv, "h", options, NULL)) != -1) {
        int bad = 0;
        switch (c) {
        case 'c': uri = optarg; break;
        case 'n': bad = vi_parse_long("varimp_canprobe", "--count", optarg, 0, 100000000L, &count); break;
        case 'p': bad = vi_parse_long("varimp_canprobe", "--period-us", optarg, 0, 10000000L, &period_us); break;
        case 's': bad = vi_parse_long("varimp_canprobe", "--seed", optarg, 1, 0x7FFFFFFFL, &seed); break;
        case 'm': messages = optarg; break;
        case 'A': key = optarg; break;
        case 't': bad = vi_parse_long("varimp_canprobe", "--timeout-ms", optarg, 0, 86400000L, &timeout_ms); break;
        case 'h': usage(stdout); return 0;
        case 'V': printf("varimp_canprobe %s\n", VARIMP_VERSION); return 0;
        default: usage(stderr); return 2;
        }
        if (bad) return 2;
    }
    if (!uri || optind != argc - 1 || (strcmp(argv[optind], "send") != 0 && strcmp(argv[optind], "recv") != 0)) {
        usage(stderr);
        return 2;
    }
    if (messages) {
        for (const char *p = messages; *p;) {
            const char *e = strchr(p, ',');
            const size_t n = e ? (size_t)(e - p) : strlen(p);
            char name[64];
            snprintf(name, sizeof name, "%.*s", (int)n, p);
            if (n >= sizeof name || !vi_dbc_find_name(name)) {
                fprintf(stderr, "varimp_canprobe: --messages: '%.*s' is not a DBC message\n", (int)n, p);
                return 2;
            }
            p += n + (e ? 1 : 0);
        }
    }
    if (key) {
        const int krc = vi_auth_open_for(&auth, key, VI_AUTH_ADOPT_SESSION, "varimp_canprobe");
        if (krc != 0) return krc;
        with_auth = 1;
    }
    rng_state = 0x9E3779B97F4A7C15ULL ^ (uint64_t)seed;
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);

    vi_can_link link;
    const int rc = vi_can_open(&link, uri);
    if (rc != VI_OK) {
        if (rc == VI_E_SYS)
            fprintf(stderr, "varimp_canprobe: cannot open --can %s: %s\n", uri, strerror(errno));
        else
            fprintf(stderr, "varimp_canprobe: cannot open --can %s: %s (expected %s)\n", uri, vi_strerror(rc),
                    vi_can_uri_help());
        return rc == VI_E_ARG ? 2 : 1;
    }
    const int sending = strcmp(argv[optind], "send") == 0;
    const int status = sending && with_auth && wait_session(&link, timeout_ms) != 0 ? 1
                       : sending ? do_send(&link, count < 0 ? 1 : count, period_us, messages)
                                 : do_recv(&link, count, timeout_ms);
    vi_can_close(&link);
    return status;
}
