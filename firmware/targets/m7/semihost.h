/* Arm semihosting (the debugger's, here QEMU's, console and exit) for the target test programs: output
 * of text and integers without printf (newlib's printf of floats allocates), and the exit status. */
#ifndef VI_M7_SEMIHOST_H
#define VI_M7_SEMIHOST_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

void vi_sh_write(const char *text);
void vi_sh_write_u64(uint64_t v);   /* decimal */
void vi_sh_write_hex64(uint64_t v); /* 0x and 16 hex digits (a double's bits, for the host to decode) */
void vi_sh_exit(int status) __attribute__((noreturn)); /* 0: QEMU exits 0, else 1 */

#ifdef __cplusplus
}
#endif
#endif
