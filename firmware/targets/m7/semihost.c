#include "semihost.h"

enum { SYS_WRITE0 = 0x04, SYS_EXIT = 0x18 };
enum { ADP_STOPPED_APPLICATION_EXIT = 0x20026, ADP_STOPPED_RUNTIME_ERROR = 0x20023 };

/* BKPT 0xAB traps to the semihosting host with the operation in r0 and its argument in r1 */
static int call(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void vi_sh_write(const char *text) { call(SYS_WRITE0, text); }

void vi_sh_write_u64(uint64_t v)
{
    char buf[21], *p = buf + sizeof buf - 1;
    *p = '\0';
    do *--p = (char)('0' + v % 10);
    while (v /= 10);
    vi_sh_write(p);
}

void vi_sh_write_hex64(uint64_t v)
{
    char buf[19] = "0x";
    for (int i = 0; i < 16; ++i) buf[2 + i] = "0123456789abcdef"[(v >> (60 - 4 * i)) & 0xf];
    buf[18] = '\0';
    vi_sh_write(buf);
}

void vi_sh_exit(int status)
{
    call(SYS_EXIT, (const void *)(uintptr_t)(status == 0 ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUNTIME_ERROR));
    for (;;) {}
}
