/* socketcan backend of the CAN link: a raw AF_CAN socket with CAN FD frames enabled. */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "common/vi_error.h"
#include "io/can_link.h"

int vi_can_socketcan_open(vi_can_link *link, const char *iface)
{
    if (iface[0] == '\0' || strlen(iface) >= IFNAMSIZ) return VI_E_ARG;
    const int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) return VI_E_SYS;
    link->rx_fd = fd;
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    strncpy(ifr.ifr_name, iface, IFNAMSIZ - 1);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return VI_E_SYS;
    const int on = 1;
    /* A classic-only interface (mtu 16) refuses FD frames; the link still carries classic frames then. */
    link->fd_frames = setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0;
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) return VI_E_SYS;
    return VI_OK;
}

int vi_can_socketcan_send(vi_can_link *link, const vi_can_frame *f, int n)
{
    struct canfd_frame raw[VI_CAN_BATCH];
    struct iovec iov[VI_CAN_BATCH];
    struct mmsghdr msgs[VI_CAN_BATCH];
    memset(raw, 0, sizeof raw);
    memset(msgs, 0, sizeof msgs);
    for (int i = 0; i < n; ++i) {
        raw[i].can_id = f[i].id | ((f[i].flags & VI_CAN_FLAG_EXTENDED) ? CAN_EFF_FLAG : 0u);
        raw[i].len = f[i].len;
        memcpy(raw[i].data, f[i].data, f[i].len);
        size_t size = CAN_MTU;
        if (f[i].flags & VI_CAN_FLAG_FD) {
            if (!link->fd_frames) return VI_E_UNSUPPORTED;
            raw[i].flags = (uint8_t)(CANFD_FDF | ((f[i].flags & VI_CAN_FLAG_BRS) ? CANFD_BRS : 0));
            size = CANFD_MTU;
        }
        iov[i] = (struct iovec){.iov_base = &raw[i], .iov_len = size};
        msgs[i].msg_hdr.msg_iov = &iov[i];
        msgs[i].msg_hdr.msg_iovlen = 1;
    }
    return vi_can_send_queue(link->rx_fd, msgs, n);
}

int vi_can_socketcan_fill(vi_can_link *link) { return vi_can_fill_queue(link, 0); }

int vi_can_socketcan_fill_within(vi_can_link *link, int64_t *left_us)
{
    return vi_can_fill_queue_within(link, 0, left_us);
}

int vi_can_socketcan_take(vi_can_link *link, int i, vi_can_frame *f)
{
    struct canfd_frame raw;
    const size_t n = link->rxq.len[i];
    if (n != CAN_MTU && n != CANFD_MTU) {
        link->stats.rx_malformed++;
        return 0;
    }
    memcpy(&raw, link->rxq.raw[i], n);
    if (raw.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) {
        link->stats.rx_unsupported++;
        return 0;
    }
    vi_can_frame out = {0};
    const int extended = (raw.can_id & CAN_EFF_FLAG) != 0;
    out.id = raw.can_id & (extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    out.len = raw.len;
    out.flags = (uint8_t)((extended ? VI_CAN_FLAG_EXTENDED : 0) | (n == CANFD_MTU ? VI_CAN_FLAG_FD : 0) |
                          ((n == CANFD_MTU && (raw.flags & CANFD_BRS)) ? VI_CAN_FLAG_BRS : 0));
    if (!vi_can_frame_valid(&out)) {
        link->stats.rx_malformed++;
        return 0;
    }
    memcpy(out.data, raw.data, out.len);
    *f = out;
    return 1;
}
