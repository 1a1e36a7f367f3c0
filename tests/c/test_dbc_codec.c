/* The C codec that cantools generates from the DBC, against cantools' Python encode/decode:
 * byte-for-byte on pack, value-for-value on unpack (vectors from gen_dbc_vectors.py, path in
 * VARIMP_DBC_VECTORS). Every DBC message must have vectors. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "protocol/dbc_table.h"

static int hex_to_bytes(const char *hex, uint8_t *out, size_t cap)
{
    const size_t n = strlen(hex);
    if (n % 2 || n / 2 > cap) return -1;
    for (size_t i = 0; i < n / 2; ++i) {
        unsigned b;
        if (sscanf(hex + 2 * i, "%2x", &b) != 1) return -1;
        out[i] = (uint8_t)b;
    }
    return (int)(n / 2);
}

static void test_codec_matches_cantools(void **state)
{
    (void)state;
    const char *path = getenv("VARIMP_DBC_VECTORS");
    assert_non_null(path);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    size_t per_message[16] = {0};
    size_t lines = 0;
    char name[64], hex[256];
    int n;
    while (fscanf(f, "%63s %d", name, &n) == 2) {
        const vi_dbc_message *m = vi_dbc_find_name(name);
        assert_non_null(m);
        assert_int_equal(n, m->n_signals);
        double in[VI_DBC_MAX_SIGNALS], out_ref[VI_DBC_MAX_SIGNALS], out_c[VI_DBC_MAX_SIGNALS];
        for (int i = 0; i < n; ++i) assert_int_equal(fscanf(f, "%lf", &in[i]), 1);
        assert_int_equal(fscanf(f, "%255s", hex), 1);
        for (int i = 0; i < n; ++i) assert_int_equal(fscanf(f, "%lf", &out_ref[i]), 1);
        uint8_t ref[64], packed[64];
        assert_int_equal(hex_to_bytes(hex, ref, sizeof ref), m->len);
        memset(packed, 0xA5, sizeof packed);
        assert_int_equal(m->pack(in, packed, sizeof packed), VI_OK);
        if (memcmp(packed, ref, m->len) != 0) {
            fprintf(stderr, "%s vector %zu: C pack differs from cantools\n", name, per_message[m - vi_dbc_messages]);
            fail();
        }
        assert_int_equal(m->unpack(out_c, ref, m->len), VI_OK);
        for (int i = 0; i < n; ++i) {
            if (out_c[i] != out_ref[i]) {
                fprintf(stderr, "%s.%s: C decodes %.17g, cantools %.17g\n", name, m->signals[i].name, out_c[i],
                        out_ref[i]);
                fail();
            }
        }
        per_message[m - vi_dbc_messages]++;
        lines++;
    }
    assert_true(feof(f));
    fclose(f);
    for (size_t i = 0; i < vi_dbc_message_count; ++i) {
        if (per_message[i] < 10) fprintf(stderr, "no vectors for %s\n", vi_dbc_messages[i].name);
        assert_true(per_message[i] >= 10);
    }
    assert_true(lines >= 10 * vi_dbc_message_count);
}

static void test_pack_refuses_out_of_range_and_nonfinite(void **state)
{
    (void)state;
    const vi_dbc_message *m = vi_dbc_find_name("JointState");
    assert_non_null(m);
    double v[VI_DBC_MAX_SIGNALS] = {0};
    uint8_t buf[64];
    const int q1 = vi_dbc_signal_index(m, "Q1");
    assert_true(q1 >= 0);
    assert_int_equal(m->pack(v, buf, sizeof buf), VI_OK);
    v[q1] = 8.5; /* beyond the 24-bit range of +-8.388608 rad */
    assert_int_equal(m->pack(v, buf, sizeof buf), VI_E_RANGE);
    v[q1] = NAN;
    assert_int_equal(m->pack(v, buf, sizeof buf), VI_E_NONFINITE);
    v[q1] = INFINITY;
    assert_int_equal(m->pack(v, buf, sizeof buf), VI_E_NONFINITE);
    v[q1] = 0.0;
    assert_int_equal(m->unpack(v, buf, 63), VI_E_LENGTH);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_codec_matches_cantools),
        cmocka_unit_test(test_pack_refuses_out_of_range_and_nonfinite),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
