/* AES-128 (FIPS-197) and AES-CMAC (NIST SP 800-38B, RFC 4493): the message authentication code an authenticated
 * frame would carry (AUTOSAR SecOC's profiles truncate it to 24 or 28 bits). Written here, not taken from a
 * library, so that the Cortex-M7 core has it without a heap or an OS: every function works on caller-owned
 * fixed-size state, no allocation, no globals. The S-box and the round table are computed once per key context
 * (GF(2^8) inverse and the affine map), not typed as tables. Checked against FIPS-197 Appendix C.1, RFC 4493's four
 * examples and Python's cryptography on random messages (tests/c/test_cmac.c, tests/py/test_cmac.py). Not hardened
 * against timing side channels (table lookups), which a bus node's attacker here cannot observe. */
#ifndef VI_CMAC_H
#define VI_CMAC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_AES_BLOCK = 16, VI_AES128_KEY = 16 };

typedef struct vi_cmac {
    uint32_t te[256];                           /* a round's SubBytes + MixColumns per input byte */
    uint8_t sbox[256];                          /* SubBytes */
    uint8_t round_keys[11 * VI_AES_BLOCK];      /* the expanded key */
    uint8_t k1[VI_AES_BLOCK], k2[VI_AES_BLOCK]; /* CMAC's subkeys */
} vi_cmac;

/* The context of one key: S-box, round keys, subkeys. */
void vi_cmac_init(vi_cmac *c, const uint8_t key[VI_AES128_KEY]);
/* One AES-128 block encryption with the context's key (out may be in). */
void vi_aes128_encrypt(const vi_cmac *c, const uint8_t in[VI_AES_BLOCK], uint8_t out[VI_AES_BLOCK]);
/* The full 128-bit CMAC of n bytes (n may be 0). */
void vi_cmac_compute(const vi_cmac *c, const uint8_t *msg, size_t n, uint8_t mac[VI_AES_BLOCK]);

#ifdef __cplusplus
}
#endif
#endif
