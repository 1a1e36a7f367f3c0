/* The key file of --auth-key and the plant's session, for authenticated frames (frame_auth.h): the key is exactly
 * 16 bytes (AES-128) in a regular file readable by its owner only; its bytes are never printed, and an error names
 * the file and what is wrong with it. The session is 32 bits from the kernel's random source. No link here: the
 * programs' sending is io/auth_link.h, varimp-franka's bridge (robot_link) uses this alone. */
#ifndef VI_AUTH_KEY_H
#define VI_AUTH_KEY_H

#include <stddef.h>
#include <stdint.h>

#include "protocol/frame_auth.h"

#ifdef __cplusplus
extern "C" {
#endif

/* VI_OK with key filled, or VI_E_ARG / VI_E_SYS with why[size] saying what (the key is zeroed then). */
int vi_auth_key_load(const char *path, uint8_t key[VI_AES128_KEY], char *why, size_t size);

/* 32 bits from the kernel's random source (getrandom): VI_OK or VI_E_SYS. */
int vi_auth_session_draw(uint32_t *session);

/* a for the key file at path, role OWN with a session drawn: VI_OK, or VI_E_ARG (the file) / VI_E_SYS with
 * why[size]. The key leaves no copy on the stack. */
int vi_auth_key_open(vi_frame_auth *a, const char *path, vi_auth_role role, char *why, size_t size);

#ifdef __cplusplus
}
#endif
#endif
