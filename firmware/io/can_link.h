/* The CAN link: one small interface over two backends, chosen by URI.
 *
 *   socketcan:IFACE        raw AF_CAN socket on IFACE (e.g. socketcan:vcan0), CAN FD enabled, classic too
 *   udpmc:GROUP:PORT       python-can's udp_multicast format over IPv4 multicast (e.g.
 *                          udpmc:239.74.163.2:43113; "udpmc" alone means that default), TTL 1; python-can
 *                          joins with interface="udp_multicast". Datagrams this link sent are dropped.
 *
 * No allocation: a vi_can_link is plain storage the caller owns. Errors are return codes; a malformed
 * frame or datagram is counted in the stats and skipped, never returned and never fatal. */
#ifndef VI_CAN_LINK_H
#define VI_CAN_LINK_H

#include <netinet/in.h>
#include <stdint.h>

#include "io/can_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_CAN_URI_MAX = 96 };

typedef struct vi_can_link_stats {
    uint64_t tx_frames;      /* frames sent */
    uint64_t rx_frames;      /* frames returned by vi_can_recv */
    uint64_t rx_malformed;   /* datagrams or frames that are no valid CAN frame (skipped) */
    uint64_t rx_unsupported; /* remote and error frames (skipped) */
    uint64_t rx_own_echo;    /* udpmc: our own datagrams looped back (skipped) */
} vi_can_link_stats;

typedef enum { VI_CAN_CLOSED = 0, VI_CAN_SOCKETCAN, VI_CAN_UDPMC } vi_can_backend;

typedef struct vi_can_link {
    vi_can_backend backend;
    int rx_fd;                   /* socketcan: the one socket; udpmc: the group member */
    int tx_fd;                   /* udpmc: a connected sender with its own port (-1 for socketcan) */
    int fd_frames;               /* socketcan: 1 when CAN FD frames are enabled on the socket */
    struct sockaddr_in self;     /* udpmc: our sender's address, to drop our own echoes */
    vi_can_link_stats stats;
    char uri[VI_CAN_URI_MAX];
} vi_can_link;

/* Opens the link named by uri. VI_OK, VI_E_ARG (bad URI; see vi_can_uri_help), VI_E_SYS (errno set). */
int vi_can_open(vi_can_link *link, const char *uri);

/* Sends one frame. VI_OK, VI_E_MALFORMED (frame invalid for CAN), VI_E_UNSUPPORTED (FD frame on a
 * classic-only socket), VI_E_SYS, VI_E_CLOSED. */
int vi_can_send(vi_can_link *link, const vi_can_frame *f);

/* Waits up to timeout_us (0: poll, < 0: forever) for one valid frame. 1 with *f filled, 0 on timeout,
 * VI_E_SYS or VI_E_CLOSED. Malformed input is counted and skipped within the same wait. EINTR returns 0. */
int vi_can_recv(vi_can_link *link, vi_can_frame *f, int64_t timeout_us);

/* vi_can_open for a program: 0, or the exit code (2 for a bad URI, 1 for a system error) after printing
 * "PROG: cannot open --can URI: why" to stderr. */
int vi_can_open_for(vi_can_link *link, const char *uri, const char *prog);

/* Closes the link; safe to call twice. */
void vi_can_close(vi_can_link *link);

/* One line naming the URI forms, for --help texts. */
const char *vi_can_uri_help(void);

/* Backends (can_socketcan.c, can_udpmc.c); callers use the functions above. */
int vi_can_socketcan_open(vi_can_link *link, const char *iface);
int vi_can_socketcan_send(vi_can_link *link, const vi_can_frame *f);
int vi_can_socketcan_read(vi_can_link *link, vi_can_frame *f); /* 1 frame, 0 skipped, < 0 error */
int vi_can_udpmc_open(vi_can_link *link, const char *group_port);
int vi_can_udpmc_send(vi_can_link *link, const vi_can_frame *f);
int vi_can_udpmc_read(vi_can_link *link, vi_can_frame *f); /* 1 frame, 0 skipped, < 0 error */

#ifdef __cplusplus
}
#endif
#endif
