/* udpmc backend of the CAN link: python-can's udp_multicast format over IPv4 multicast. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "common/vi_error.h"
#include "io/can_link.h"
#include "io/udpmc_codec.h"

static const char default_group[] = "239.74.163.2"; /* python-can's IPv4 default */
enum { DEFAULT_PORT = 43113, MULTICAST_TTL = 1 };

/* "GROUP:PORT:TTL", "GROUP:PORT", "GROUP" or "" -> address and multicast TTL (default 1, python-can's; 0
 * keeps every datagram on this host); VI_E_ARG unless GROUP is an IPv4 multicast address, PORT in 1..65535
 * and TTL in 0..255. */
static int parse_group_port(const char *spec, struct sockaddr_in *out, int *ttl)
{
    char group[INET_ADDRSTRLEN] = "";
    long port = DEFAULT_PORT, hops = MULTICAST_TTL;
    const char *colon = strchr(spec, ':');
    const size_t glen = colon ? (size_t)(colon - spec) : strlen(spec);
    if (glen >= sizeof group) return VI_E_ARG;
    memcpy(group, spec, glen);
    group[glen] = '\0';
    if (glen == 0) snprintf(group, sizeof group, "%s", default_group);
    if (colon) {
        char *end = NULL;
        errno = 0;
        port = strtol(colon + 1, &end, 10);
        if (errno || end == colon + 1 || (*end != '\0' && *end != ':') || port < 1 || port > 65535) return VI_E_ARG;
        if (*end == ':') {
            const char *t = end + 1;
            errno = 0;
            hops = strtol(t, &end, 10);
            if (errno || end == t || *end != '\0' || hops < 0 || hops > 255) return VI_E_ARG;
        }
    }
    memset(out, 0, sizeof *out);
    out->sin_family = AF_INET;
    out->sin_port = htons((uint16_t)port);
    if (inet_pton(AF_INET, group, &out->sin_addr) != 1) return VI_E_ARG;
    if (!IN_MULTICAST(ntohl(out->sin_addr.s_addr))) return VI_E_ARG;
    *ttl = (int)hops;
    return VI_OK;
}

int vi_can_udpmc_open(vi_can_link *link, const char *group_port)
{
    struct sockaddr_in group;
    int ttl;
    if (parse_group_port(group_port, &group, &ttl) != VI_OK) return VI_E_ARG;
    link->backend = VI_CAN_UDPMC;

    /* Member socket: bound to the group and port (shared with python-can peers on this host). */
    link->rx_fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (link->rx_fd < 0) return VI_E_SYS;
    const int on = 1;
    if (setsockopt(link->rx_fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on) < 0 ||
        setsockopt(link->rx_fd, SOL_SOCKET, SO_REUSEPORT, &on, sizeof on) < 0)
        return VI_E_SYS;
    if (bind(link->rx_fd, (const struct sockaddr *)&group, sizeof group) < 0) return VI_E_SYS;
    struct ip_mreq mreq = {.imr_multiaddr = group.sin_addr, .imr_interface = {htonl(INADDR_ANY)}};
    if (setsockopt(link->rx_fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) < 0) return VI_E_SYS;

    /* Sender socket: its own ephemeral port, so the member socket can tell our echoes from peers'. */
    link->tx_fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (link->tx_fd < 0) return VI_E_SYS;
    const unsigned char loop = 1; /* peers on this host must hear us */
    if (setsockopt(link->tx_fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) < 0 ||
        setsockopt(link->tx_fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) < 0)
        return VI_E_SYS;
    if (connect(link->tx_fd, (const struct sockaddr *)&group, sizeof group) < 0) return VI_E_SYS;
    socklen_t len = sizeof link->self;
    if (getsockname(link->tx_fd, (struct sockaddr *)&link->self, &len) < 0) return VI_E_SYS;
    return VI_OK;
}

int vi_can_udpmc_send(vi_can_link *link, const vi_can_frame *f)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint8_t buf[VI_UDPMC_MAX_DATAGRAM];
    const int n = vi_udpmc_encode(f, (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9, buf, sizeof buf);
    if (n < 0) return n;
    ssize_t sent;
    do sent = send(link->tx_fd, buf, (size_t)n, 0); while (sent < 0 && errno == EINTR);
    if (sent < 0) return VI_E_SYS;
    if (sent != n) { errno = EIO; return VI_E_SYS; }
    return VI_OK;
}

int vi_can_udpmc_read(vi_can_link *link, vi_can_frame *f)
{
    uint8_t buf[VI_UDPMC_MAX_DATAGRAM + 1]; /* one spare byte shows an oversized datagram */
    struct sockaddr_in from;
    socklen_t from_len = sizeof from;
    ssize_t n;
    do n = recvfrom(link->rx_fd, buf, sizeof buf, MSG_TRUNC, (struct sockaddr *)&from, &from_len);
    while (n < 0 && errno == EINTR);
    if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : VI_E_SYS;
    if (from_len == sizeof from && from.sin_port == link->self.sin_port &&
        from.sin_addr.s_addr == link->self.sin_addr.s_addr) {
        link->stats.rx_own_echo++;
        return 0;
    }
    if ((size_t)n > VI_UDPMC_MAX_DATAGRAM) { link->stats.rx_malformed++; return 0; }
    const int rc = vi_udpmc_decode(buf, (size_t)n, f, NULL);
    if (rc == VI_E_UNSUPPORTED) { link->stats.rx_unsupported++; return 0; }
    if (rc != VI_OK) { link->stats.rx_malformed++; return 0; }
    return 1;
}
