/* LD_PRELOAD shim for linux.uml on hosts whose XSAVE area is larger than the one UML knows.
 *
 * Why: Debian's UML keeps a 2696-byte XSAVE buffer, but on a host with AMX the kernel's XSAVE area is
 * 11008 bytes and PTRACE_SETREGSET(NT_X86_XSTATE) is accepted only at full size, so UML panics starting
 * init ("ptrace set fp regs failed, errno = 14"). On a short SETREGSET of NT_X86_XSTATE we read the
 * tracee's full state, lay UML's bytes over its start and write the full buffer back. Every other call,
 * and every call on a host whose XSAVE area fits, passes through unchanged. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <elf.h>
#include <stdarg.h>
#include <string.h>
#include <sys/ptrace.h>
#include <sys/types.h>
#include <sys/uio.h>

#ifndef NT_X86_XSTATE
#define NT_X86_XSTATE 0x202
#endif

typedef long (*ptrace_fn)(enum __ptrace_request, pid_t, void *, void *);

enum { XSTATE_MAX_BYTES = 1 << 16 };
static __thread unsigned char full_state[XSTATE_MAX_BYTES] __attribute__((aligned(64)));

long ptrace(enum __ptrace_request request, ...)
{
    va_list ap;
    va_start(ap, request);
    pid_t pid = va_arg(ap, pid_t);
    void *addr = va_arg(ap, void *);
    void *data = va_arg(ap, void *);
    va_end(ap);

    static ptrace_fn real_ptrace;
    if (!real_ptrace) real_ptrace = (ptrace_fn)dlsym(RTLD_NEXT, "ptrace");

    if (request == PTRACE_SETREGSET && (unsigned long)addr == NT_X86_XSTATE && data) {
        struct iovec *uml_iov = (struct iovec *)data;
        struct iovec full = {full_state, sizeof full_state};
        if (real_ptrace(PTRACE_GETREGSET, pid, addr, &full) == 0 && full.iov_len > uml_iov->iov_len) {
            memcpy(full_state, uml_iov->iov_base, uml_iov->iov_len);
            return real_ptrace(PTRACE_SETREGSET, pid, addr, &full);
        }
    }
    return real_ptrace(request, pid, addr, data);
}
