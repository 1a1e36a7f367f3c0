#define _GNU_SOURCE
#include "io/auth_key.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/vi_error.h"

static int refuse(uint8_t *key, char *why, size_t size, int rc, const char *path, const char *what)
{
    memset(key, 0, VI_AES128_KEY);
    snprintf(why, size, "--auth-key %s: %s", path, what);
    return rc;
}

int vi_auth_key_load(const char *path, uint8_t key[VI_AES128_KEY], char *why, size_t size)
{
    char what[160];
    const int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) return refuse(key, why, size, VI_E_SYS, path, strerror(errno));
    struct stat st;
    int rc = VI_OK;
    if (fstat(fd, &st) != 0) {
        rc = refuse(key, why, size, VI_E_SYS, path, strerror(errno));
    } else if (!S_ISREG(st.st_mode)) {
        rc = refuse(key, why, size, VI_E_ARG, path, "not a regular file");
    } else if (st.st_mode & (S_IRWXG | S_IRWXO)) {
        snprintf(what, sizeof what, "readable or writable by others than its owner (mode %04o): chmod 600 it",
                 (unsigned)(st.st_mode & 07777));
        rc = refuse(key, why, size, VI_E_ARG, path, what);
    } else if (st.st_size != VI_AES128_KEY) {
        snprintf(what, sizeof what, "%lld bytes; a key is exactly %d (make one with varimp-keygen)",
                 (long long)st.st_size, VI_AES128_KEY);
        rc = refuse(key, why, size, VI_E_ARG, path, what);
    } else if (read(fd, key, VI_AES128_KEY) != VI_AES128_KEY) {
        rc = refuse(key, why, size, VI_E_SYS, path, "could not read its 16 bytes");
    }
    close(fd);
    return rc;
}

int vi_auth_session_draw(uint32_t *session)
{
    return getrandom(session, sizeof *session, 0) == (ssize_t)sizeof *session ? VI_OK : VI_E_SYS;
}

int vi_auth_key_open(vi_frame_auth *a, const char *path, vi_auth_role role, char *why, size_t size)
{
    uint8_t key[VI_AES128_KEY];
    int rc = vi_auth_key_load(path, key, why, size);
    uint32_t session = 0;
    if (rc == VI_OK && role == VI_AUTH_OWN_SESSION && vi_auth_session_draw(&session) != VI_OK) {
        snprintf(why, size, "drawing the authentication session: %s", strerror(errno));
        rc = VI_E_SYS;
    }
    if (rc == VI_OK) vi_frame_auth_init(a, key, role, session);
    memset(key, 0, sizeof key);
    return rc;
}
