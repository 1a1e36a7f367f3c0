#include "protocol/cmac.h"

#include <string.h>

/* multiplication in GF(2^8) modulo x^8 + x^4 + x^3 + x + 1 */
static uint8_t gf_mul(uint8_t a, uint8_t b)
{
    uint8_t p = 0;
    for (int i = 0; i < 8; ++i) {
        if (b & 1u) p ^= a;
        const uint8_t hi = (uint8_t)(a & 0x80u);
        a = (uint8_t)(a << 1);
        if (hi) a ^= 0x1bu;
        b = (uint8_t)(b >> 1);
    }
    return p;
}

static uint8_t rotl8(uint8_t x, int s) { return (uint8_t)((x << s) | (x >> (8 - s))); }

/* FIPS-197 5.1.1: the multiplicative inverse (0 for 0), then the affine map with 0x63 */
static void make_sbox(uint8_t sbox[256])
{
    for (int x = 0; x < 256; ++x) {
        uint8_t inv = 0;
        if (x) { /* x^254 = x^-1 */
            uint8_t r = 1, base = (uint8_t)x;
            for (int e = 254; e; e >>= 1) {
                if (e & 1) r = gf_mul(r, base);
                base = gf_mul(base, base);
            }
            inv = r;
        }
        sbox[x] = (uint8_t)(inv ^ rotl8(inv, 1) ^ rotl8(inv, 2) ^ rotl8(inv, 3) ^ rotl8(inv, 4) ^ 0x63u);
    }
}

/* FIPS-197 5.2: 44 words from the 4 of the key */
static void expand_key(vi_cmac *c, const uint8_t key[VI_AES128_KEY])
{
    uint8_t *w = c->round_keys, rcon = 1;
    memcpy(w, key, VI_AES128_KEY);
    for (int i = 4; i < 44; ++i) {
        uint8_t t[4];
        memcpy(t, w + 4 * (i - 1), 4);
        if (i % 4 == 0) {
            const uint8_t t0 = t[0];
            t[0] = (uint8_t)(c->sbox[t[1]] ^ rcon);
            t[1] = c->sbox[t[2]];
            t[2] = c->sbox[t[3]];
            t[3] = c->sbox[t0];
            rcon = gf_mul(rcon, 2);
        }
        for (int j = 0; j < 4; ++j) w[4 * i + j] = (uint8_t)(w[4 * (i - 4) + j] ^ t[j]);
    }
}

static uint32_t rotl32(uint32_t x, int s) { return (x << s) | (x >> (32 - s)); }

/* one column of the state, little-endian: byte r is row r */
static uint32_t load32(const uint8_t *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static void store32(uint8_t *b, uint32_t w)
{
    b[0] = (uint8_t)w, b[1] = (uint8_t)(w >> 8), b[2] = (uint8_t)(w >> 16), b[3] = (uint8_t)(w >> 24);
}

/* A round as one table: te[x] is MixColumns' column (2 S(x), S(x), S(x), 3 S(x)), rows 0..3; a byte in row r
 * of the input column enters rotated by 8 r bits (ShiftRows picks the column, the rotation the row). */
static void make_round_table(vi_cmac *c)
{
    for (int x = 0; x < 256; ++x) {
        const uint8_t s = c->sbox[x];
        c->te[x] = (uint32_t)gf_mul(s, 2) | (uint32_t)s << 8 | (uint32_t)s << 16 | (uint32_t)gf_mul(s, 3) << 24;
    }
}

void vi_aes128_encrypt(const vi_cmac *c, const uint8_t in[VI_AES_BLOCK], uint8_t out[VI_AES_BLOCK])
{
    const uint8_t *rk = c->round_keys;
    uint32_t w[4], t[4];
    for (int col = 0; col < 4; ++col) w[col] = load32(in + 4 * col) ^ load32(rk + 4 * col);
    for (int round = 1; round < 10; ++round) {
        for (int col = 0; col < 4; ++col)
            t[col] = c->te[w[col] & 0xffu] ^ rotl32(c->te[(w[(col + 1) % 4] >> 8) & 0xffu], 8) ^
                     rotl32(c->te[(w[(col + 2) % 4] >> 16) & 0xffu], 16) ^ rotl32(c->te[w[(col + 3) % 4] >> 24], 24) ^
                     load32(rk + VI_AES_BLOCK * round + 4 * col);
        memcpy(w, t, sizeof w);
    }
    for (int col = 0; col < 4; ++col) { /* the last round: SubBytes and ShiftRows, no MixColumns */
        const uint32_t x = (uint32_t)c->sbox[w[col] & 0xffu] | (uint32_t)c->sbox[(w[(col + 1) % 4] >> 8) & 0xffu] << 8 |
                           (uint32_t)c->sbox[(w[(col + 2) % 4] >> 16) & 0xffu] << 16 |
                           (uint32_t)c->sbox[w[(col + 3) % 4] >> 24] << 24;
        store32(out + 4 * col, x ^ load32(rk + VI_AES_BLOCK * 10 + 4 * col));
    }
}

/* RFC 4493 2.3: the doubling of a block in GF(2^128) */
static void dbl(const uint8_t in[VI_AES_BLOCK], uint8_t out[VI_AES_BLOCK])
{
    const uint8_t carry = (uint8_t)(in[0] >> 7);
    for (int i = 0; i < VI_AES_BLOCK - 1; ++i) out[i] = (uint8_t)((in[i] << 1) | (in[i + 1] >> 7));
    out[VI_AES_BLOCK - 1] = (uint8_t)((in[VI_AES_BLOCK - 1] << 1) ^ (carry ? 0x87u : 0u));
}

void vi_cmac_init(vi_cmac *c, const uint8_t key[VI_AES128_KEY])
{
    make_sbox(c->sbox);
    make_round_table(c);
    expand_key(c, key);
    uint8_t L[VI_AES_BLOCK] = {0};
    vi_aes128_encrypt(c, L, L);
    dbl(L, c->k1);
    dbl(c->k1, c->k2);
}

void vi_cmac_compute(const vi_cmac *c, const uint8_t *msg, size_t n, uint8_t mac[VI_AES_BLOCK])
{
    const size_t blocks = n ? (n + VI_AES_BLOCK - 1) / VI_AES_BLOCK : 1;
    const int complete = n && n % VI_AES_BLOCK == 0;
    uint8_t x[VI_AES_BLOCK] = {0};
    for (size_t b = 0; b + 1 < blocks; ++b) {
        for (int i = 0; i < VI_AES_BLOCK; ++i) x[i] ^= msg[VI_AES_BLOCK * b + (size_t)i];
        vi_aes128_encrypt(c, x, x);
    }
    /* the last block: XOR K1 if complete, else padded with 10..0 and XOR K2 */
    const size_t at = VI_AES_BLOCK * (blocks - 1), left = n - at;
    for (size_t i = 0; i < VI_AES_BLOCK; ++i) {
        const uint8_t m = i < left ? msg[at + i] : (i == left ? 0x80u : 0u);
        x[i] ^= (uint8_t)(m ^ (complete ? c->k1[i] : c->k2[i]));
    }
    vi_aes128_encrypt(c, x, mac);
}
