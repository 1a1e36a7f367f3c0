#define _GNU_SOURCE
#include "io/can_link.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "common/vi_error.h"

const char *vi_can_uri_help(void)
{
    return "socketcan:IFACE (e.g. socketcan:vcan0) or udpmc:GROUP:PORT[:TTL] (e.g. udpmc:239.74.163.2:43113; TTL 0 keeps "
           "it on this host, default 1)";
}

int vi_can_open(vi_can_link *link, const char *uri)
{
    if (!link || !uri) return VI_E_ARG;
    *link = (vi_can_link){.backend = VI_CAN_CLOSED, .rx_fd = -1, .tx_fd = -1};
    if (strlen(uri) >= sizeof link->uri) return VI_E_ARG;
    int rc;
    if (strncmp(uri, "socketcan:", 10) == 0) rc = vi_can_socketcan_open(link, uri + 10);
    else if (strcmp(uri, "udpmc") == 0) rc = vi_can_udpmc_open(link, "");
    else if (strncmp(uri, "udpmc:", 6) == 0) rc = vi_can_udpmc_open(link, uri + 6);
    else return VI_E_ARG;
    if (rc != VI_OK) {
        const int saved = errno;
        vi_can_close(link);
        errno = saved;
        return rc;
    }
    snprintf(link->uri, sizeof link->uri, "%s", uri);
    return VI_OK;
}

int vi_can_send(vi_can_link *link, const vi_can_frame *f)
{
    if (!link || !f) return VI_E_ARG;
    if (!vi_can_frame_valid(f)) return VI_E_MALFORMED;
    int rc;
    switch (link->backend) {
    case VI_CAN_SOCKETCAN: rc = vi_can_socketcan_send(link, f); break;
    case VI_CAN_UDPMC: rc = vi_can_udpmc_send(link, f); break;
    default: return VI_E_CLOSED;
    }
    if (rc == VI_OK) link->stats.tx_frames++;
    return rc;
}

static int64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int vi_can_recv(vi_can_link *link, vi_can_frame *f, int64_t timeout_us)
{
    if (!link || !f) return VI_E_ARG;
    if (link->backend == VI_CAN_CLOSED) return VI_E_CLOSED;
    const int64_t deadline = timeout_us < 0 ? INT64_MAX : now_us() + timeout_us;
    for (;;) {
        int wait_ms = -1;
        if (timeout_us >= 0) {
            const int64_t left = deadline - now_us();
            /* round up, so a short timeout still waits instead of spinning */
            wait_ms = left <= 0 ? 0 : (int)((left + 999) / 1000);
        }
        struct pollfd p = {.fd = link->rx_fd, .events = POLLIN};
        const int n = poll(&p, 1, wait_ms);
        if (n < 0) return errno == EINTR ? 0 : VI_E_SYS;
        if (n == 0) return 0;
        const int rc = link->backend == VI_CAN_SOCKETCAN ? vi_can_socketcan_read(link, f)
                                                         : vi_can_udpmc_read(link, f);
        if (rc == 1) {
            link->stats.rx_frames++;
            return 1;
        }
        if (rc < 0) return rc;
        if (timeout_us >= 0 && now_us() >= deadline) return 0;
    }
}

void vi_can_close(vi_can_link *link)
{
    if (!link) return;
    if (link->rx_fd >= 0) close(link->rx_fd);
    if (link->tx_fd >= 0) close(link->tx_fd);
    link->rx_fd = link->tx_fd = -1;
    link->backend = VI_CAN_CLOSED;
}

int vi_can_open_for(vi_can_link *link, const char *uri, const char *prog)
{
    const int rc = vi_can_open(link, uri);
    if (rc == VI_OK) return 0;
    fprintf(stderr, "%s: cannot open --can %s: %s%s\n", prog, uri, rc == VI_E_SYS ? "" : "unknown URI form, expected ",
            rc == VI_E_SYS ? strerror(errno) : vi_can_uri_help());
    return rc == VI_E_ARG ? 2 : 1;
}
