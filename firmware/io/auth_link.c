#include "io/auth_link.h"

#include <stdio.h>

#include "common/vi_error.h"

int vi_auth_open_for(vi_frame_auth *a, const char *path, vi_auth_role role, const char *prog)
{
    char why[512];
    const int rc = vi_auth_key_open(a, path, role, why, sizeof why);
    if (rc == VI_OK) return 0;
    fprintf(stderr, "%s: %s\n", prog, why);
    return rc == VI_E_ARG ? 2 : 1;
}

int vi_can_send_sealed(vi_can_link *link, vi_frame_auth *auth, const vi_can_frame *f, int n)
{
    if (!auth) return vi_can_send_many(link, f, n);
    vi_can_frame out[VI_CAN_BATCH];
    int n_out = 0;
    const int rc = vi_frame_auth_seal(auth, f, n, out, VI_CAN_BATCH, &n_out);
    return rc != VI_OK ? rc : vi_can_send_many(link, out, n_out);
}
