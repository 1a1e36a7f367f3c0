/* Authenticated frames on a program's link (frame_auth.h): the key's context for --auth-key (io/auth_key.h) with
 * the error said as a program says it, and sending a batch with each frame's tag after it. */
#ifndef VI_AUTH_LINK_H
#define VI_AUTH_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "io/auth_key.h"
#include "io/can_link.h"
#include "protocol/frame_auth.h"

#ifdef __cplusplus
extern "C" {
#endif

/* For a program: a (role OWN draws the Session) from the key file at path. 0, or the exit code (2 for a bad key file,
 * 1 for a system error) after printing "PROG: why" to stderr. */
int vi_auth_open_for(vi_frame_auth *a, const char *path, vi_auth_role role, const char *prog);

/* vi_can_send_many of f[n] (1..VI_CAN_BATCH / 2), each followed by its tag when auth is not NULL. */
int vi_can_send_sealed(vi_can_link *link, vi_frame_auth *auth, const vi_can_frame *f, int n);

#ifdef __cplusplus
}
#endif
#endif
