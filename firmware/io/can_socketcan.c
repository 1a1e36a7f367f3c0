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
    link->backend = VI_CAN_SOCKETCAN;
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

int vi_can_socketcan_send(vi_can_link *link, const vi_can_frame *f)
{
    struct canfd_frame raw;
    memset(&raw, 0, sizeof raw);
    raw.can_id = f->id | ((f->flags & VI_CAN_FLAG_EXTENDED) ? CAN_EFF_FLAG : 0u);
    raw.len = f->len;
    memcpy(raw.data, f->data, f->len);
    size_t size = CAN_MTU;
    if (f->flags & VI_CAN_FLAG_FD) {
        if (!link->fd_frames) return VI_E_UNSUPPORTED;
        raw.flags = (uint8_t)(CANFD_FDF | ((f->flags & VI_CAN_FLAG_BRS) ? CANFD_BRS : 0));
        size = CANFD_MTU;
    }
    ssize_t n;
    do n = write(link->rx_fd, &raw, size); while (n < 0 && errno == EINTR);
    if (n < 0) return VI_E_SYS;
    if ((size_t)n != size) { errno = EIO; return VI_E_SYS; }
    return VI_OK;
}

int vi_can_socketcan_read(vi_can_link *link, vi_can_frame *f)
{
    struct canfd_frame raw;
    ssize_t n;
    do n = read(link->rx_fd, &raw, sizeof raw); while (n < 0 && errno == EINTR);
    if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : VI_E_SYS;
    if (n != CAN_MTU && n != CANFD_MTU) { link->stats.rx_malformed++; return 0; }
    if (raw.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) { link->stats.rx_unsupported++; return 0; }
    vi_can_frame out = {0};
    const int extended = (raw.can_id & CAN_EFF_FLAG) != 0;
    out.id = raw.can_id & (extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    out.len = raw.len;
    out.flags = (uint8_t)((extended ? VI_CAN_FLAG_EXTENDED : 0) |
                          (n == CANFD_MTU ? VI_CAN_FLAG_FD : 0) |
                          ((n == CANFD_MTU && (raw.flags & CANFD_BRS)) ? VI_CAN_FLAG_BRS : 0));
    if (!vi_can_frame_valid(&out)) { link->stats.rx_malformed++; return 0; }
    memcpy(out.data, raw.data, out.len);
    *f = out;
    return 1;
}
