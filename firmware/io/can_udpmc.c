/* udpmc backend of the CAN link: python-can's udp_multicast format over IPv4 multicast. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <linux/filter.h>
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

/* Our own datagrams come back to our member socket (IP_MULTICAST_LOOP, which peers on this host need):
 * a socket filter drops them in the kernel, so they cost no wake-up and no read. Best effort: without it
 * vi_can_udpmc_take drops them. A UDP socket's filter sees the datagram from its UDP header on. */
static void own_echo_filter(int fd, const struct sockaddr_in *self)
{
    struct sock_filter code[] = {
        BPF_STMT(BPF_LD | BPF_H | BPF_ABS, 0), /* UDP source port */
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, ntohs(self->sin_port), 0, 3),
        BPF_STMT(BPF_LD | BPF_W | BPF_ABS, (uint32_t)SKF_NET_OFF + 12), /* IPv4 source address */
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, ntohl(self->sin_addr.s_addr), 0, 1),
        BPF_STMT(BPF_RET | BPF_K, 0),           /* ours: drop */
        BPF_STMT(BPF_RET | BPF_K, 0xffffffffu), /* keep */
    };
    const struct sock_fprog prog = {.len = sizeof code / sizeof code[0], .filter = code};
    (void)setsockopt(fd, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof prog);
}

int vi_can_udpmc_open(vi_can_link *link, const char *group_port)
{
    struct sockaddr_in group;
    int ttl;
    if (parse_group_port(group_port, &group, &ttl) != VI_OK) return VI_E_ARG;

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
    own_echo_filter(link->rx_fd, &link->self);
    return VI_OK;
}

int vi_can_udpmc_send(vi_can_link *link, const vi_can_frame *f, int n)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    const double stamp_s = (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
    uint8_t buf[VI_CAN_BATCH][VI_UDPMC_MAX_DATAGRAM];
    struct iovec iov[VI_CAN_BATCH];
    struct mmsghdr msgs[VI_CAN_BATCH];
    memset(msgs, 0, sizeof msgs);
    for (int i = 0; i < n; ++i) {
        const int len = vi_udpmc_encode(&f[i], stamp_s, buf[i], sizeof buf[i]);
        if (len < 0) return len;
        iov[i] = (struct iovec){.iov_base = buf[i], .iov_len = (size_t)len};
        msgs[i].msg_hdr.msg_iov = &iov[i];
        msgs[i].msg_hdr.msg_iovlen = 1;
    }
    return vi_can_send_queue(link->tx_fd, msgs, n);
}

int vi_can_udpmc_fill(vi_can_link *link) { return vi_can_fill_queue(link, MSG_TRUNC); }

int vi_can_udpmc_fill_within(vi_can_link *link, int64_t *left_us)
{
    return vi_can_fill_queue_within(link, MSG_TRUNC, left_us);
}

int vi_can_udpmc_take(vi_can_link *link, int i, vi_can_frame *f)
{
    const vi_can_rx_queue *q = &link->rxq;
    if (q->from_len[i] == sizeof q->from[i] && q->from[i].sin_port == link->self.sin_port &&
        q->from[i].sin_addr.s_addr == link->self.sin_addr.s_addr) {
        link->stats.rx_own_echo++; /* only when the kernel filter (own_echo_filter) is missing */
        return 0;
    }
    if (q->len[i] > VI_UDPMC_MAX_DATAGRAM) {
        link->stats.rx_malformed++;
        return 0;
    }
    const int rc = vi_udpmc_decode(q->raw[i], q->len[i], f, NULL);
    if (rc == VI_E_UNSUPPORTED) {
        link->stats.rx_unsupported++;
        return 0;
    }
    if (rc != VI_OK) {
        link->stats.rx_malformed++;
        return 0;
    }
    return 1;
}
