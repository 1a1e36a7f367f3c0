/* Authenticated frames on a link (frame_auth.h), the parts that need an operating system: the key file of
 * --auth-key (exactly 16 bytes, AES-128, a regular file readable by its owner only; its bytes are never printed, an
 * error names the file and what is wrong with it), the plant's Session (32 random bits) and sending a batch with
 * each frame's tag after it. */
#ifndef VI_AUTH_LINK_H
#define VI_AUTH_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "io/can_link.h"
#include "protocol/frame_auth.h"

#ifdef __cplusplus
extern "C" {
#endif

/* VI_OK with key filled, or VI_E_ARG / VI_E_SYS with why[size] saying what (the key is zeroed then). */
int vi_auth_key_load(const char *path, uint8_t key[VI_AES128_KEY], char *why, size_t size);

/* 32 bits from the kernel's random source (getrandom): VI_OK or VI_E_SYS. */
int vi_auth_session_draw(uint32_t *session);

/* For a program: a (role OWN draws the Session) from the key file at path. 0, or the exit code (2 for a bad key file,
 * 1 for a system error) after printing "PROG: why" to stderr. */
int vi_auth_open_for(vi_frame_auth *a, const char *path, vi_auth_role role, const char *prog);

/* vi_can_send_many of f[n] (1..VI_CAN_BATCH / 2), each followed by its tag when auth is not NULL. */
int vi_can_send_sealed(vi_can_link *link, vi_frame_auth *auth, const vi_can_frame *f, int n);

#ifdef __cplusplus
}
#endif
#endif
