/* AES-128 and AES-CMAC against their standards' own vectors: FIPS-197 Appendix C.1 (one block) and the four
 * examples of RFC 4493 section 4 (0, 16, 40 and 64 bytes), with the subkeys K1 and K2 of its section 4. The same
 * code against Python's cryptography on random keys and messages: tests/py/test_cmac.py. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "protocol/cmac.h"

static void hex(const char *text, uint8_t *out, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        unsigned v = 0;
        for (int k = 0; k < 2; ++k) {
            const char ch = text[2 * i + (size_t)k];
            v = v * 16u + (unsigned)(ch <= '9' ? ch - '0' : ch - 'a' + 10);
        }
        out[i] = (uint8_t)v;
    }
}

static void test_fips197_c1(void **state)
{
    (void)state;
    uint8_t key[16], in[16], want[16], out[16];
    hex("000102030405060708090a0b0c0d0e0f", key, 16);
    hex("00112233445566778899aabbccddeeff", in, 16);
    hex("69c4e0d86a7b0430d8cdb78070b4c55a", want, 16);
    vi_cmac c;
    vi_cmac_init(&c, key);
    vi_aes128_encrypt(&c, in, out);
    assert_memory_equal(out, want, 16);
    assert_int_equal(c.sbox[0x00], 0x63);
    assert_int_equal(c.sbox[0x53], 0xed); /* FIPS-197 5.1.1's worked example */
}

static const char *RFC4493_KEY = "2b7e151628aed2a6abf7158809cf4f3c";
static const char *RFC4493_MSG = "6bc1bee22e409f96e93d7e117393172aae2d8a571e03ac9c9eb76fac45af8e51"
                                 "30c81c46a35ce411e5fbc1191a0a52eff69f2445df4f9b17ad2b417be66c3710";

static void test_rfc4493_subkeys_and_examples(void **state)
{
    (void)state;
    uint8_t key[16], msg[64], want[16], mac[16];
    hex(RFC4493_KEY, key, 16);
    hex(RFC4493_MSG, msg, 64);
    vi_cmac c;
    vi_cmac_init(&c, key);
    hex("fbeed618357133667c85e08f7236a8de", want, 16);
    assert_memory_equal(c.k1, want, 16);
    hex("f7ddac306ae266ccf90bc11ee46d513b", want, 16);
    assert_memory_equal(c.k2, want, 16);
    const struct {
        size_t n;
        const char *mac;
    } examples[] = {{0, "bb1d6929e95937287fa37d129b756746"},
                    {16, "070a16b46b4d4144f79bdd9dd04a287c"},
                    {40, "dfa66747de9ae63030ca32611497c827"},
                    {64, "51f0bebf7e3b9d92fc49741779363cfe"}};
    for (size_t i = 0; i < sizeof examples / sizeof examples[0]; ++i) {
        hex(examples[i].mac, want, 16);
        vi_cmac_compute(&c, msg, examples[i].n, mac);
        assert_memory_equal(mac, want, 16);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_fips197_c1),
                                       cmocka_unit_test(test_rfc4493_subkeys_and_examples)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
