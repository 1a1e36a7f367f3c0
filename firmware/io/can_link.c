#define _GNU_SOURCE
#include "io/can_link.h"

#include <errno.h>
#include <poll.h>
#include <sys/select.h>
#include <sched.h>
#include <sys/socket.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "common/vi_error.h"
#include "io/can_fault.h"

const char *vi_can_uri_help(void)
{
    return "socketcan:IFACE (e.g. socketcan:vcan0), udpmc:GROUP:PORT[:TTL] (e.g. udpmc:239.74.163.2:43113; TTL 0 keeps "
           "it on this host, default 1) or shm:NAME (shared memory between programs on this host, NAME of "
           "[A-Za-z0-9._-]); faulty:OPTIONS:URI adds a seeded fault model (e.g. faulty:drop=0.05,seed=7:shm:run1)";
}

int64_t vi_can_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t vi_can_wait_us(int64_t left_us) { return left_us <= 0 ? left_us : (left_us + 999) / 1000 * 1000; }

int vi_can_fd_wait(vi_can_link *link, int64_t *left_us)
{
    const int fd = link->rx_fd;
    const int64_t wait_us = vi_can_wait_us(*left_us);
    if (fd < FD_SETSIZE) {
        /* select, not poll: Linux writes what is left of the timeout back into it, so a wait costs no clock
         * read (in User-Mode Linux every clock read is a system call of ~35 us) */
        fd_set readable;
        FD_ZERO(&readable);
        FD_SET(fd, &readable);
        struct timeval tv = {.tv_sec = (time_t)(wait_us / 1000000), .tv_usec = (suseconds_t)(wait_us % 1000000)};
        const int n = select(fd + 1, &readable, NULL, NULL, wait_us < 0 ? NULL : &tv);
        if (wait_us >= 0) {
            const int64_t left = *left_us - (wait_us - ((int64_t)tv.tv_sec * 1000000 + tv.tv_usec));
            *left_us = n == 0 || left < 0 ? 0 : left;
        }
        return n < 0 ? VI_E_SYS : n > 0;
    }
    const int64_t t0 = vi_can_now_us();
    struct pollfd p = {.fd = fd, .events = POLLIN};
    const int n = poll(&p, 1, wait_us < 0 ? -1 : (int)(wait_us / 1000));
    if (wait_us >= 0) {
        const int64_t left = *left_us - (vi_can_now_us() - t0);
        *left_us = n == 0 || left < 0 ? 0 : left;
    }
    return n < 0 ? VI_E_SYS : n > 0;
}

static const vi_can_ops kBackends[] = {
    {"socketcan:", VI_CAN_SOCKETCAN, vi_can_socketcan_open, vi_can_socketcan_send, vi_can_socketcan_fill,
     vi_can_socketcan_fill_within, vi_can_socketcan_take, vi_can_fd_wait, NULL, NULL},
    {"udpmc:", VI_CAN_UDPMC, vi_can_udpmc_open, vi_can_udpmc_send, vi_can_udpmc_fill, vi_can_udpmc_fill_within,
     vi_can_udpmc_take, vi_can_fd_wait, NULL, NULL},
    {"shm:", VI_CAN_SHM, vi_can_shm_open, vi_can_shm_send, vi_can_shm_fill, NULL, vi_can_shm_take, vi_can_shm_wait,
     vi_can_shm_close, vi_can_shm_explain},
};

/* the backend that uri's scheme names, and in *rest what follows the scheme; NULL for none */
static const vi_can_ops *find_backend(const char *uri, const char **rest)
{
    const char *name = strcmp(uri, "udpmc") == 0 ? "udpmc:" : uri; /* "udpmc": the default group and port */
    for (size_t i = 0; i < sizeof kBackends / sizeof kBackends[0]; ++i) {
        const size_t n = strlen(kBackends[i].scheme);
        if (strncmp(name, kBackends[i].scheme, n) == 0) {
            *rest = name + n;
            return &kBackends[i];
        }
    }
    return NULL;
}

/* faulty:OPTIONS:URI's options into *p: the inner URI, or NULL with why[size] */
static const char *faulty_parse(const char *uri, vi_can_fault_params *p, char *why, int size)
{
    const char *options = uri + strlen("faulty:"), *inner = strchr(options, ':');
    char opts[256];
    if (!inner || (size_t)(inner - options) >= sizeof opts) {
        snprintf(why, (size_t)size, "faulty: expected faulty:OPTION=VALUE,...:URI");
        return NULL;
    }
    snprintf(opts, sizeof opts, "%.*s", (int)(inner - options), options);
    if (vi_can_fault_parse(opts, p, why, size) != VI_OK) return NULL;
    if (strncmp(inner + 1, "faulty:", 7) == 0) {
        snprintf(why, (size_t)size, "faulty: one fault model per link, not one inside another");
        return NULL;
    }
    return inner + 1;
}

/* faulty:OPTIONS:URI: URI opened, and the fault model of its send path allocated (at open, never in a loop) */
static int open_faulty(vi_can_link *link, const char *uri)
{
    vi_can_fault_params p;
    char why[256];
    const char *inner = faulty_parse(uri, &p, why, sizeof why);
    if (!inner) return VI_E_ARG;
    const int rc = vi_can_open(link, inner);
    if (rc != VI_OK) return rc;
    link->fault = malloc(sizeof *link->fault);
    if (!link->fault) {
        vi_can_close(link);
        errno = ENOMEM;
        return VI_E_SYS;
    }
    vi_can_fault_init(link->fault, &p);
    snprintf(link->uri, sizeof link->uri, "%s", uri);
    return VI_OK;
}

int vi_can_open(vi_can_link *link, const char *uri)
{
    if (!link || !uri) return VI_E_ARG;
    memset(link, 0, sizeof *link);
    link->rx_fd = link->tx_fd = -1;
    if (strlen(uri) >= sizeof link->uri) return VI_E_ARG;
    if (strncmp(uri, "faulty:", 7) == 0) return open_faulty(link, uri);
    const char *rest = NULL;
    link->ops = find_backend(uri, &rest);
    if (!link->ops) return VI_E_ARG;
    const int rc = link->ops->open(link, rest);
    if (rc != VI_OK) {
        const int saved = errno;
        vi_can_close(link);
        errno = saved;
        return rc;
    }
    snprintf(link->uri, sizeof link->uri, "%s", uri);
    return VI_OK;
}

int vi_can_send(vi_can_link *link, const vi_can_frame *f) { return vi_can_send_many(link, f, 1); }

/* out[n] to the backend, VI_CAN_BATCH at a time */
static int send_all(vi_can_link *link, const vi_can_frame *out, int n)
{
    for (int done = 0; done < n; done += VI_CAN_BATCH) {
        const int k = n - done < VI_CAN_BATCH ? n - done : VI_CAN_BATCH;
        const int rc = link->ops->send(link, out + done, k);
        if (rc != VI_OK) return rc;
        link->stats.tx_frames += (uint64_t)k;
    }
    return VI_OK;
}

/* the delayed frames whose time has come */
static int send_due(vi_can_link *link)
{
    if (!link->fault->held) return VI_OK;
    vi_can_frame out[VI_CAN_FAULT_HELD];
    int n = 0;
    vi_can_fault_due(link->fault, 1e-3 * (double)vi_can_now_us(), out, VI_CAN_FAULT_HELD, &n);
    return send_all(link, out, n);
}

/* f[n] through the fault model: what survives it now, then what was held and is due */
static int send_faulty(vi_can_link *link, const vi_can_frame *f, int n)
{
    vi_can_frame out[VI_CAN_BATCH + 2];
    int m = 0;
    const double now_ms = link->fault->p.clock_steps ? 0.0 : 1e-3 * (double)vi_can_now_us();
    vi_can_fault_apply(link->fault, now_ms, f, n, out, VI_CAN_BATCH + 2, &m);
    const int rc = send_all(link, out, m);
    return rc != VI_OK ? rc : send_due(link);
}

int vi_can_send_many(vi_can_link *link, const vi_can_frame *f, int n)
{
    if (!link || !f || n < 1 || n > VI_CAN_BATCH) return VI_E_ARG;
    for (int i = 0; i < n; ++i)
        if (!vi_can_frame_valid(&f[i])) return VI_E_MALFORMED;
    if (!link->ops) return VI_E_CLOSED;
    if (link->fault) return send_faulty(link, f, n);
    const int rc = link->ops->send(link, f, n);
    if (rc == VI_OK) link->stats.tx_frames += (uint64_t)n;
    return rc;
}

int vi_can_send_queue(int fd, struct mmsghdr *msgs, int n)
{
    for (int done = 0; done < n;) {
        const int k = sendmmsg(fd, msgs + done, (unsigned)(n - done), 0);
        if (k < 0 && errno == EINTR) continue;
        if (k < 0) return VI_E_SYS;
        for (int i = done; i < done + k; ++i)
            if (msgs[i].msg_len != msgs[i].msg_hdr.msg_iov[0].iov_len) {
                errno = EIO;
                return VI_E_SYS;
            }
        done += k;
    }
    return VI_OK;
}

/* recvmmsg into link->rxq: recv_flags as given; a timeout (not NULL) is written back as what is left of it
 * once a datagram came (Linux). EINTR ends a read that sleeps (VI_E_SYS) so that a signal ends a wait. */
static int read_queue(vi_can_link *link, int recv_flags, struct timespec *timeout)
{
    vi_can_rx_queue *q = &link->rxq;
    struct mmsghdr msgs[VI_CAN_BATCH];
    struct iovec iov[VI_CAN_BATCH];
    memset(msgs, 0, sizeof msgs);
    for (int i = 0; i < VI_CAN_BATCH; ++i) {
        iov[i] = (struct iovec){.iov_base = q->raw[i], .iov_len = sizeof q->raw[i]};
        msgs[i].msg_hdr.msg_iov = &iov[i];
        msgs[i].msg_hdr.msg_iovlen = 1;
        msgs[i].msg_hdr.msg_name = &q->from[i];
        msgs[i].msg_hdr.msg_namelen = sizeof q->from[i];
    }
    int n;
    do n = recvmmsg(link->rx_fd, msgs, VI_CAN_BATCH, recv_flags, timeout);
    while (n < 0 && errno == EINTR && (recv_flags & MSG_DONTWAIT));
    if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : VI_E_SYS;
    for (int i = 0; i < n; ++i) {
        q->len[i] = msgs[i].msg_len;
        q->from_len[i] = msgs[i].msg_hdr.msg_namelen;
    }
    q->count = n;
    q->next = 0;
    return n;
}

int vi_can_fill_queue(vi_can_link *link, int recv_flags) { return read_queue(link, recv_flags | MSG_DONTWAIT, NULL); }

int vi_can_fill_queue_within(vi_can_link *link, int recv_flags, int64_t *left_us)
{
    const int64_t wait_us = vi_can_wait_us(*left_us);
    if (wait_us == 0) return vi_can_fill_queue(link, recv_flags);
    if (wait_us < 0 || wait_us < link->rx_timeout_us) {
        /* shorter than the read's timeout (the rest of a budget), or without limit (a read without SO_RCVTIMEO is
         * restarted after a signal handler with SA_RESTART, select never is): select, as without wait_in_read */
        int n = 0;
        while (n == 0 && *left_us != 0) {
            const int ready = vi_can_fd_wait(link, left_us);
            if (ready <= 0) return ready;
            n = vi_can_fill_queue(link, recv_flags);
        }
        return n;
    }
    /* recvmmsg sleeps for the first datagram up to SO_RCVTIMEO, set only when the wait grows; with it set a
     * signal ends the read (EINTR, never restarted) */
    if (wait_us != link->rx_timeout_us) {
        const struct timeval tv = {.tv_sec = (time_t)(wait_us / 1000000), .tv_usec = (suseconds_t)(wait_us % 1000000)};
        if (setsockopt(link->rx_fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv) != 0) return VI_E_SYS;
        link->rx_timeout_us = wait_us;
    }
    struct timespec ts = {.tv_sec = (time_t)(wait_us / 1000000), .tv_nsec = (long)(wait_us % 1000000) * 1000};
    const int n = read_queue(link, recv_flags | MSG_WAITFORONE, &ts);
    if (n >= 0) {
        /* nothing came: the whole timeout passed (to a tick); else Linux left in ts what was not waited */
        const int64_t left = n == 0 ? 0 : *left_us - (wait_us - ((int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000));
        *left_us = left > 0 ? left : 0;
    }
    return n;
}

/* The next frame: from what the last read queued, else (fill) from one read of the socket without waiting.
 * 1, 0 (none, or only skipped ones), < 0 error. */
static int read_one(vi_can_link *link, vi_can_frame *f, int fill)
{
    vi_can_rx_queue *q = &link->rxq;
    for (;; fill = 0) {
        while (q->next < q->count) {
            const int i = q->next++;
            if (link->ops->take(link, i, f) == 1) {
                link->stats.rx_frames++;
                return 1;
            }
        }
        if (!fill) return 0;
        const int n = link->ops->fill(link);
        if (n <= 0) return n;
    }
}

int vi_can_recv(vi_can_link *link, vi_can_frame *f, int64_t timeout_us)
{
    int64_t left_us = timeout_us < 0 ? -1 : timeout_us;
    return vi_can_recv_within(link, f, &left_us);
}

int vi_can_recv_within(vi_can_link *link, vi_can_frame *f, int64_t *left_us)
{
    if (!link || !f || !left_us) return VI_E_ARG;
    if (!link->ops) return VI_E_CLOSED;
    if (*left_us < -1) *left_us = -1;
    if (link->fault && send_due(link) != VI_OK) return VI_E_SYS;
    int rc = read_one(link, f, 0); /* queued by an earlier read: no system call */
    if (rc != 0) return rc;
    if (link->spin_us > 0 && *left_us != 0) {
        const int64_t t0 = vi_can_now_us();
        const int64_t spin_end = t0 + (*left_us >= 0 && *left_us < link->spin_us ? *left_us : link->spin_us);
        do {
            if ((rc = read_one(link, f, 1)) != 0) break;
            sched_yield();
        } while (vi_can_now_us() < spin_end);
        if (*left_us > 0) {
            const int64_t left = *left_us - (vi_can_now_us() - t0);
            *left_us = left > 0 ? left : 0;
        }
        if (rc != 0) return rc;
    }
    const int in_read = link->wait_in_read && link->ops->fill_within;
    for (;;) {
        /* the common case costs no clock read: the backend's wait says what is left */
        const int n = in_read ? link->ops->fill_within(link, left_us) : link->ops->wait(link, left_us);
        if (n < 0) return errno == EINTR ? 0 : VI_E_SYS;
        if (n == 0) return 0;
        if ((rc = read_one(link, f, !in_read)) != 0) return rc;
        if (*left_us == 0) return 0;
    }
}

int vi_can_lockstep_check(const vi_can_link *link, const char *prog)
{
    if (!link->fault || (link->fault->p.delay_ms <= 0.0 && link->fault->p.jitter_ms <= 0.0)) return 0;
    fprintf(stderr,
            "%s: --can %s: delay_ms and jitter_ms hold frames by the wall clock, and in lock-step every held command "
            "is stale: delay the loop with varimp_plant --state-delay-ms instead\n",
            prog, link->uri);
    return 2;
}

vi_can_backend vi_can_backend_of(const vi_can_link *link)
{
    return link && link->ops ? link->ops->backend : VI_CAN_CLOSED;
}

void vi_can_close(vi_can_link *link)
{
    if (!link) return;
    if (link->ops && link->ops->release) link->ops->release(link);
    if (link->rx_fd >= 0) close(link->rx_fd);
    if (link->tx_fd >= 0) close(link->tx_fd);
    link->rx_fd = link->tx_fd = -1;
    link->ops = NULL;
    link->rxq.count = link->rxq.next = 0;
    free(link->fault);
    link->fault = NULL;
}

int vi_can_open_for(vi_can_link *link, const char *uri, const char *prog)
{
    const int rc = vi_can_open(link, uri);
    if (rc == VI_OK) return 0;
    const int err = errno;
    const char *rest = NULL;
    const vi_can_ops *ops = rc == VI_E_SYS ? find_backend(uri, &rest) : NULL;
    char hint[256];
    vi_can_fault_params p;
    if (rc == VI_E_ARG && strncmp(uri, "faulty:", 7) == 0 && !faulty_parse(uri, &p, hint, sizeof hint)) {
        fprintf(stderr, "%s: cannot open --can %s: %s\n", prog, uri, hint);
        return 2;
    }
    if (ops && ops->explain && ops->explain(rest, err, hint, sizeof hint)) {
        fprintf(stderr, "%s: cannot open --can %s: %s\n", prog, uri, hint);
        return 1;
    }
    fprintf(stderr, "%s: cannot open --can %s: %s%s\n", prog, uri, rc == VI_E_SYS ? "" : "unknown URI form, expected ",
            rc == VI_E_SYS ? strerror(err) : vi_can_uri_help());
    return rc == VI_E_ARG ? 2 : 1;
}
