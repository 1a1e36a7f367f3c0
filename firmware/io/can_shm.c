/* shm backend of the CAN link: a bus in shared memory between the programs of one host (co-simulation).
 *
 * Why: in a lock-step run on one machine, most of a step's wall time over udpmc is the kernel's (a multicast
 * send with its loopback copy is 16-25 us, two wake-ups more); here a frame is a copy into shared memory and
 * a reader that polls sees it at once. The frames are the same CAN frames as on any other backend: the
 * programs pack, check and count them as they do on a real bus.
 *
 * The segment (/dev/shm/varimp-can-NAME) is a ring of VI_CAN_SHM_SLOTS frames behind a small header. A
 * writer claims the next index (an atomic counter, so several writers never share a slot), fills the slot and
 * publishes it with a sequence word, seqlock style: 2i+1 while slot i is written, 2i+2 once it is whole. A
 * reader keeps its own cursor: it takes slot i only when the word says 2i+2 before and after the copy, stops
 * at the first slot not yet published (frames stay in the order they were claimed), and skips ahead,
 * counting what it lost, when writers have lapped it. Readers that sleep wait on a futex bumped by every
 * send. A link sees the frames sent after it opened, never its own (like a bus member).
 *
 * The segment outlives the programs: whoever starts them removes it when the run is over
 * (vi_can_shm_unlink; varimp_tools.logged_run does), and a later run on the same NAME reuses it, each
 * member starting at the ring's head. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/futex.h>
#include <limits.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include "common/vi_error.h"
#include "io/can_link.h"

enum { SHM_MAGIC = 0x76694353u /* "viCS" */, SHM_VERSION = 1, SHM_MASK = VI_CAN_SHM_SLOTS - 1 };

typedef struct shm_slot {
    _Atomic uint64_t seq; /* 2i+1 while slot i is written, 2i+2 once it is whole */
    uint32_t sender;      /* the writing link's id: a reader skips its own */
    vi_can_frame frame;
} shm_slot;

struct vi_can_shm_bus {
    _Atomic uint32_t magic; /* SHM_MAGIC, stored last by the creator */
    uint32_t version, slots, slot_size;
    _Atomic uint64_t head;     /* the next index a writer claims */
    _Atomic uint32_t next_id;  /* link ids */
    _Atomic uint32_t wake;     /* futex word: +1 per send */
    _Atomic uint32_t sleepers; /* readers in futex_wait (a writer calls futex_wake only for them) */
    shm_slot ring[VI_CAN_SHM_SLOTS];
};

_Static_assert((VI_CAN_SHM_SLOTS & SHM_MASK) == 0, "the ring's size is a power of two");
_Static_assert(sizeof(vi_can_frame) <= VI_CAN_RAW_MAX, "a frame fits a receive queue entry");
_Static_assert(ATOMIC_LLONG_LOCK_FREE == 2 && ATOMIC_INT_LOCK_FREE == 2, "shared-memory atomics must be lock-free");

/* NAME: 1..48 of [A-Za-z0-9._-], so that the path is one file in /dev/shm. */
static int shm_path(const char *name, char *path, size_t size)
{
    const size_t n = strlen(name);
    if (n == 0 || n > 48) return VI_E_ARG;
    for (size_t i = 0; i < n; ++i) {
        const char c = name[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
              c == '-'))
            return VI_E_ARG;
    }
    if (name[0] == '.') return VI_E_ARG;
    snprintf(path, size, "/varimp-can-%s", name);
    return VI_OK;
}

static void pause_ms(int ms)
{
    const struct timespec ts = {.tv_sec = 0, .tv_nsec = (long)ms * 1000000L};
    nanosleep(&ts, NULL);
}

int vi_can_shm_open(vi_can_link *link, const char *name)
{
    char path[64];
    if (shm_path(name, path, sizeof path) != VI_OK) return VI_E_ARG;
    int fd = shm_open(path, O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    const int created = fd >= 0;
    if (!created && errno == EEXIST) fd = shm_open(path, O_RDWR | O_CLOEXEC, 0600);
    if (fd < 0) return VI_E_SYS;
    link->rx_fd = fd;
    const size_t size = sizeof(struct vi_can_shm_bus);
    if (created && ftruncate(fd, (off_t)size) < 0) return VI_E_SYS;
    /* a creator that has not sized it yet: wait for it, a little */
    struct stat st;
    for (int tries = 0;; ++tries) {
        if (fstat(fd, &st) < 0) return VI_E_SYS;
        if (st.st_size != 0 || tries == 200) break;
        pause_ms(5);
    }
    if ((size_t)st.st_size != size) {
        errno = EPROTO;
        return VI_E_SYS;
    }
    void *p = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (p == MAP_FAILED) return VI_E_SYS;
    struct vi_can_shm_bus *bus = p;
    link->shm = bus;
    if (created) { /* ftruncate gave zeros: the header, then the magic that says it is whole */
        bus->version = SHM_VERSION;
        bus->slots = VI_CAN_SHM_SLOTS;
        bus->slot_size = (uint32_t)sizeof(shm_slot);
        atomic_store(&bus->magic, SHM_MAGIC);
    }
    for (int tries = 0; atomic_load(&bus->magic) != SHM_MAGIC && tries < 200; ++tries) pause_ms(5);
    if (atomic_load(&bus->magic) != SHM_MAGIC || bus->version != SHM_VERSION || bus->slots != VI_CAN_SHM_SLOTS ||
        bus->slot_size != sizeof(shm_slot)) {
        errno = EPROTO;
        return VI_E_SYS;
    }
    link->shm_id = atomic_fetch_add(&bus->next_id, 1) + 1;
    link->shm_cursor = atomic_load(&bus->head);
    return VI_OK;
}

int vi_can_shm_unlink(const char *name)
{
    char path[64];
    if (shm_path(name, path, sizeof path) != VI_OK) return VI_E_ARG;
    return shm_unlink(path) == 0 || errno == ENOENT ? VI_OK : VI_E_SYS;
}

static long futex(_Atomic uint32_t *word, int op, uint32_t val, const struct timespec *timeout)
{
    return syscall(SYS_futex, (uint32_t *)word, op, val, timeout, NULL, 0);
}

int vi_can_shm_send(vi_can_link *link, const vi_can_frame *f, int n)
{
    struct vi_can_shm_bus *bus = link->shm;
    for (int k = 0; k < n; ++k) {
        const uint64_t i = atomic_fetch_add(&bus->head, 1);
        shm_slot *s = &bus->ring[i & SHM_MASK];
        atomic_store(&s->seq, 2 * i + 1);
        s->sender = link->shm_id;
        s->frame = f[k];
        atomic_store(&s->seq, 2 * i + 2); /* seq_cst: the frame is visible before the word says so */
    }
    atomic_fetch_add(&bus->wake, 1);
    if (atomic_load(&bus->sleepers) > 0) futex(&bus->wake, FUTEX_WAKE, INT_MAX, NULL);
    return VI_OK;
}

int vi_can_shm_fill(vi_can_link *link)
{
    struct vi_can_shm_bus *bus = link->shm;
    vi_can_rx_queue *q = &link->rxq;
    int n = 0;
    while (n < VI_CAN_BATCH) {
        const uint64_t i = link->shm_cursor;
        const shm_slot *s = &bus->ring[i & SHM_MASK];
        const uint64_t before = atomic_load(&s->seq);
        if (before < 2 * i + 2) break; /* not yet published (or claimed, being written) */
        if (before == 2 * i + 2) {
            const uint32_t sender = s->sender;
            vi_can_frame f;
            memcpy(&f, (const void *)&s->frame, sizeof f);
            if (atomic_load(&s->seq) == before) { /* not overwritten while we copied */
                link->shm_cursor = i + 1;
                if (sender == link->shm_id) {
                    link->stats.rx_own_echo++;
                    continue;
                }
                memcpy(q->raw[n], &f, sizeof f);
                q->len[n++] = (uint32_t)sizeof f;
                continue;
            }
        }
        /* lapped: writers are a ring ahead; go on from the oldest slot that is still whole */
        const uint64_t head = atomic_load(&bus->head);
        const uint64_t oldest = head > VI_CAN_SHM_SLOTS / 2 ? head - VI_CAN_SHM_SLOTS / 2 : 0;
        link->stats.rx_lost += oldest > i ? oldest - i : 1;
        link->shm_cursor = oldest > i ? oldest : i + 1;
    }
    q->count = n;
    q->next = 0;
    return n;
}

int vi_can_shm_take(vi_can_link *link, int i, vi_can_frame *f)
{
    memcpy(f, link->rxq.raw[i], sizeof *f);
    if (!vi_can_frame_valid(f)) {
        link->stats.rx_malformed++;
        return 0;
    } /* a writer that is no varimp link */
    return 1;
}

int vi_can_shm_wait(vi_can_link *link, int64_t *left_us)
{
    struct vi_can_shm_bus *bus = link->shm;
    const uint32_t seen = atomic_load(&bus->wake); /* before looking: a send after this changes it */
    const shm_slot *s = &bus->ring[link->shm_cursor & SHM_MASK];
    if (atomic_load(&s->seq) >= 2 * link->shm_cursor + 2 || *left_us == 0) return 1;
    const int64_t t0 = *left_us > 0 ? vi_can_now_us() : 0, wait_us = vi_can_wait_us(*left_us);
    struct timespec ts = {.tv_sec = (time_t)(wait_us / 1000000), .tv_nsec = (long)(wait_us % 1000000) * 1000L};
    atomic_fetch_add(&bus->sleepers, 1);
    const long rc = futex(&bus->wake, FUTEX_WAIT, seen, *left_us < 0 ? NULL : &ts);
    const int saved = errno;
    atomic_fetch_sub(&bus->sleepers, 1);
    if (*left_us > 0) { /* the futex does not say what is left: the clock (vDSO here; shm is no UML path) */
        const int64_t left = *left_us - (vi_can_now_us() - t0);
        *left_us = left > 0 && !(rc != 0 && saved == ETIMEDOUT) ? left : 0;
    }
    if (rc == 0 || saved == EAGAIN) return 1;
    if (saved == ETIMEDOUT) return 0;
    errno = saved;
    return VI_E_SYS;
}

void vi_can_shm_close(vi_can_link *link)
{
    if (link->shm) munmap(link->shm, sizeof(struct vi_can_shm_bus));
    link->shm = NULL;
}

int vi_can_shm_explain(const char *name, int err, char *buf, size_t size)
{
    if (err == EPROTO)
        snprintf(buf, size,
                 "/dev/shm/varimp-can-%s is no varimp CAN ring of this layout (another program's, or an "
                 "older build's): remove it or choose another NAME",
                 name);
    else if (err == ENOENT)
        snprintf(buf, size,
                 "this host has no /dev/shm (a tmpfs for shared memory): mount one (mount -t tmpfs shm "
                 "/dev/shm) or use a udpmc: or socketcan: bus");
    return err == EPROTO || err == ENOENT;
}
