/* libFuzzer target: the GMR model file parser (gmr_model.h). Every input is parsed as it is and once more
 * with its crc32 line replaced by the right checksum, so mutations reach the syntax and model checks behind
 * the checksum. Properties: a refusal carries a message naming the file; an accepted model has 1..16
 * components and a finite CDS at the first component's mean. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/vi_error.h"
#include "laws/gmr.h"
#include "laws/gmr_model.h"

static void parse(const char *text, size_t n)
{
    static vi_gmr_model m;
    char err[256] = "";
    if (vi_gmr_model_parse(text, n, "fuzz.gmr", &m, err, sizeof err) != VI_OK) {
        if (strncmp(err, "fuzz.gmr", 8) != 0) abort();
        return;
    }
    if (m.components < 1 || m.components > VI_GMR_MAX_COMPONENTS) abort();
    double cds[9];
    if (vi_gmr_cds(&m, m.mu_x[0], cds, NULL) != VI_OK) abort();
    for (int i = 0; i < 9; ++i)
        if (!isfinite(cds[i])) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 1u << 16) return 0;
    parse((const char *)data, size);
    /* drop a last "crc32 ..." line and append the checksum of what remains */
    size_t body = size;
    for (size_t i = size; i > 0; --i)
        if (i == 1 || data[i - 2] == '\n') {
            if (size - (i - 1) >= 6 && memcmp(data + i - 1, "crc32 ", 6) == 0) body = i - 1;
            break;
        }
    static char text[(1u << 16) + 32];
    memcpy(text, data, body);
    const unsigned long crc = vi_crc32(0, (const unsigned char *)text, body);
    const int k = snprintf(text + body, 32, "crc32 %08lx\n", crc & 0xFFFFFFFFul);
    parse(text, body + (size_t)k);
    return 0;
}
