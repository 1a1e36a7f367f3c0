/* The CAN link: one small interface over three backends, chosen by URI.
 *
 *   socketcan:IFACE        raw AF_CAN socket on IFACE (e.g. socketcan:vcan0), CAN FD enabled, classic too
 *   udpmc:GROUP:PORT       python-can's udp_multicast format over IPv4 multicast (e.g.
 *                          udpmc:239.74.163.2:43113; "udpmc" alone means that default), TTL 1; python-can
 *                          joins with interface="udp_multicast". Datagrams this link sent are dropped.
 *   shm:NAME               a bus in shared memory (/dev/shm/varimp-can-NAME) between programs on this host:
 *                          the same frames without the kernel's network path, for lock-step co-simulation
 *                          (can_shm.c). Frames this link sent are not returned to it.
 *   faulty:OPTIONS:URI     URI with a seeded fault model in this node's send path: loss and bursts, bit errors
 *                          with ISO 11898 error counting and bus-off, reordering, delay and jitter (can_fault.h)
 *
 * No allocation: a vi_can_link is plain storage the caller owns. Errors are return codes; a malformed
 * frame or datagram is counted in the stats and skipped, never returned and never fatal.
 * One system call moves several frames: vi_can_send_many sends a batch (sendmmsg: still one datagram or
 * frame each on the bus), and a receive reads all that is queued, up to VI_CAN_BATCH (recvmmsg), and
 * hands them out in order. */
#ifndef VI_CAN_LINK_H
#define VI_CAN_LINK_H

#include <netinet/in.h>
#include <stddef.h>
#include <stdint.h>

#include "io/can_frame.h"
#include "io/udpmc_codec.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_CAN_URI_MAX = 320, VI_CAN_BATCH = 8, VI_CAN_RAW_MAX = VI_UDPMC_MAX_DATAGRAM + 1, VI_CAN_SHM_SLOTS = 4096 };

typedef struct vi_can_link_stats {
    uint64_t tx_frames;      /* frames sent */
    uint64_t rx_frames;      /* frames returned by vi_can_recv */
    uint64_t rx_malformed;   /* datagrams or frames that are no valid CAN frame (skipped) */
    uint64_t rx_unsupported; /* remote and error frames (skipped) */
    uint64_t rx_own_echo;    /* udpmc, shm: our own frames looped back (skipped) */
    uint64_t rx_lost;        /* shm: frames overwritten before this link read them */
} vi_can_link_stats;

typedef enum { VI_CAN_CLOSED = 0, VI_CAN_SOCKETCAN, VI_CAN_UDPMC, VI_CAN_SHM } vi_can_backend;

struct vi_can_shm_bus;
struct vi_can_ops;
struct vi_can_fault;

/* What one read took off the socket, not yet handed out: datagrams (udpmc, one spare byte shows an
 * oversized one) or struct canfd_frame (socketcan), as read. */
typedef struct vi_can_rx_queue {
    uint8_t raw[VI_CAN_BATCH][VI_CAN_RAW_MAX];
    uint32_t len[VI_CAN_BATCH];            /* bytes read (udpmc: the datagram's real length) */
    struct sockaddr_in from[VI_CAN_BATCH]; /* udpmc: the sender */
    uint32_t from_len[VI_CAN_BATCH];
    int count, next;
} vi_can_rx_queue;

typedef struct vi_can_link {
    const struct vi_can_ops *ops; /* the backend's functions (NULL when closed) */
    int rx_fd;                    /* socketcan: the one socket; udpmc: the group member; shm: the segment */
    int tx_fd;                    /* udpmc: a connected sender with its own port (-1 for socketcan) */
    int fd_frames;                /* socketcan: 1 when CAN FD frames are enabled on the socket */
    struct sockaddr_in self;      /* udpmc: our sender's address, to drop our own echoes */
    vi_can_link_stats stats;
    int64_t spin_us;       /* vi_can_recv polls this long before it sleeps (0 after vi_can_open) */
    int wait_in_read;      /* socketcan, udpmc: 1 to sleep in the read itself, see vi_can_recv (0 after open) */
    int64_t rx_timeout_us; /* socketcan, udpmc: SO_RCVTIMEO set on rx_fd (0: none yet) */
    vi_can_rx_queue rxq;
    struct vi_can_shm_bus *shm; /* shm: the mapped segment */
    uint32_t shm_id;            /* shm: this link's id on the bus */
    uint64_t shm_cursor;        /* shm: the next ring index this link reads */
    struct vi_can_fault *fault; /* faulty: the fault model of what this link sends (allocated at open; else NULL) */
    char uri[VI_CAN_URI_MAX];
} vi_can_link;

/* Opens the link named by uri. VI_OK, VI_E_ARG (bad URI; see vi_can_uri_help), VI_E_SYS (errno set). */
int vi_can_open(vi_can_link *link, const char *uri);

/* Sends one frame. VI_OK, VI_E_MALFORMED (frame invalid for CAN), VI_E_UNSUPPORTED (FD frame on a
 * classic-only socket), VI_E_SYS, VI_E_CLOSED. */
int vi_can_send(vi_can_link *link, const vi_can_frame *f);

/* Sends n (1..VI_CAN_BATCH) frames in this order with one system call; the same codes as vi_can_send,
 * checked for every frame before any is sent (VI_E_ARG for n out of range). */
int vi_can_send_many(vi_can_link *link, const vi_can_frame *f, int n);

/* Waits up to timeout_us (0: poll, < 0: forever; a wait sleeps whole ms, see vi_can_wait_us) for one valid
 * frame. 1 with *f filled, 0 on timeout, VI_E_SYS or VI_E_CLOSED. Malformed input is counted and skipped within the
 * same wait. EINTR returns 0. The first link->spin_us of the wait read the socket without sleeping: a peer's answer
 * that comes within them is taken without the two wake-ups a sleeping receiver costs. With link->wait_in_read
 * (lock-step) a socketcan or udpmc link sleeps in the read (recvmmsg) instead of in select and then the read: one
 * system call instead of two (in User-Mode Linux each costs ~35 us). The kernel counts that read's timeout
 * (SO_RCVTIMEO) in ticks, so a wait that ends with no frame may end up to a tick (4 ms at HZ=250) early or late: right
 * for a lock-step wait, whose timeout only matters when the peer is gone, not for a real-time loop's 1 ms waits. A wait
 * shorter than the timeout set before (what is left of a budget after a skipped frame) sleeps in select as without it,
 * so the timeout is set once; so does a wait without limit, which a signal must still end (EINTR returns 0 either way).
 */
int vi_can_recv(vi_can_link *link, vi_can_frame *f, int64_t timeout_us);

/* vi_can_recv with the wait as a budget: waits up to *left_us (< 0: forever) and leaves in it what is left
 * (0 after a timeout), so a caller that waits for one frame among several (a lock-step step's command) keeps
 * one budget across calls without reading the clock (a system call in User-Mode Linux). */
int vi_can_recv_within(vi_can_link *link, vi_can_frame *f, int64_t *left_us);

/* vi_can_open for a program: 0, or the exit code (2 for a bad URI, 1 for a system error) after printing
 * "PROG: cannot open --can URI: why" to stderr. */
int vi_can_open_for(vi_can_link *link, const char *uri, const char *prog);

/* For a lock-step program: 0, or 2 after printing why a faulty link that holds frames by the wall clock (delay_ms,
 * jitter_ms) cannot serve (every held command would be stale): the plant's --state-delay-ms delays the loop. */
int vi_can_lockstep_check(const vi_can_link *link, const char *prog);

/* Which backend the link is open on (VI_CAN_CLOSED when it is not). */
vi_can_backend vi_can_backend_of(const vi_can_link *link);

/* Closes the link; safe to call twice. */
void vi_can_close(vi_can_link *link);

/* One line naming the URI forms, for --help texts. */
const char *vi_can_uri_help(void);

/* A backend (can_socketcan.c, can_udpmc.c, can_shm.c): what vi_can_open's URI scheme selects; callers use
 * the functions above. can_link.c holds the table.
 *   open: the link from the URI's rest (after the scheme); on failure vi_can_open closes what it opened.
 *   send: n valid frames. fill: what is queued, without waiting, into link->rxq (count, or VI_E_SYS).
 *   fill_within: fill that first sleeps in the read for up to *left_us (!= 0; < 0: no limit) and leaves in it
 *         what is left: count, 0 when nothing came, VI_E_SYS (NULL: the backend cannot, as shm).
 *   take: rxq entry i as a frame: 1, or 0 when it is skipped (counted in the stats).
 *   wait: sleeps until a frame may be there (1), *left_us passed (0; < 0: no limit) or an error (VI_E_SYS);
 *         leaves in *left_us what is left of it (0 when it passed).
 *   release: what the backend holds besides rx_fd and tx_fd (NULL: nothing).
 *   explain: why open failed with errno err, for a user, into buf[size] (1), or 0 to let strerror say it
 *         (NULL: always strerror); rest as for open. */
typedef struct vi_can_ops {
    const char *scheme;
    vi_can_backend backend;
    int (*open)(vi_can_link *link, const char *rest);
    int (*send)(vi_can_link *link, const vi_can_frame *f, int n);
    int (*fill)(vi_can_link *link);
    int (*fill_within)(vi_can_link *link, int64_t *left_us);
    int (*take)(vi_can_link *link, int i, vi_can_frame *f);
    int (*wait)(vi_can_link *link, int64_t *left_us);
    void (*release)(vi_can_link *link);
    int (*explain)(const char *rest, int err, char *buf, size_t size);
} vi_can_ops;

int vi_can_socketcan_open(vi_can_link *link, const char *iface);
int vi_can_socketcan_send(vi_can_link *link, const vi_can_frame *f, int n);
int vi_can_socketcan_fill(vi_can_link *link);
int vi_can_socketcan_fill_within(vi_can_link *link, int64_t *left_us);
int vi_can_socketcan_take(vi_can_link *link, int i, vi_can_frame *f);
int vi_can_udpmc_open(vi_can_link *link, const char *group_port);
int vi_can_udpmc_send(vi_can_link *link, const vi_can_frame *f, int n);
int vi_can_udpmc_fill(vi_can_link *link);
int vi_can_udpmc_fill_within(vi_can_link *link, int64_t *left_us);
int vi_can_udpmc_take(vi_can_link *link, int i, vi_can_frame *f);
int vi_can_shm_open(vi_can_link *link, const char *name);
int vi_can_shm_send(vi_can_link *link, const vi_can_frame *f, int n);
int vi_can_shm_fill(vi_can_link *link);
int vi_can_shm_take(vi_can_link *link, int i, vi_can_frame *f);
int vi_can_shm_wait(vi_can_link *link, int64_t *left_us);
void vi_can_shm_close(vi_can_link *link);
int vi_can_shm_explain(const char *name, int err, char *buf, size_t size);
/* How long a wait for left_us sleeps: whole milliseconds, rounded up, so that a short timeout still waits
 * instead of spinning (a real-time loop that asks for 5 us sleeps 1 ms); the budget left is counted from
 * left_us all the same. */
int64_t vi_can_wait_us(int64_t left_us);
/* socketcan, udpmc: readable rx_fd, as vi_can_ops.wait (can_link.c) */
int vi_can_fd_wait(vi_can_link *link, int64_t *left_us);
/* CLOCK_MONOTONIC [us] */
int64_t vi_can_now_us(void);

/* Removes the shm segment of NAME (the one "shm:NAME" opens); VI_OK also when there is none, VI_E_ARG for a
 * bad NAME. Programs that are still open on it keep their mapping. */
int vi_can_shm_unlink(const char *name);
/* recvmmsg into link->rxq with recv_flags, without waiting; count, or VI_E_SYS (can_link.c) */
int vi_can_fill_queue(vi_can_link *link, int recv_flags);
/* the same, sleeping in recvmmsg for the first datagram as vi_can_ops.fill_within (can_link.c) */
int vi_can_fill_queue_within(vi_can_link *link, int recv_flags, int64_t *left_us);
/* sendmmsg of msgs[n] (one iovec each) until all are sent whole: VI_OK or VI_E_SYS (can_link.c) */
struct mmsghdr;
int vi_can_send_queue(int fd, struct mmsghdr *msgs, int n);

#ifdef __cplusplus
}
#endif
#endif
