#include "io/udpmc_codec.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

#include "common/vi_error.h"

/* ---- writer ---- */

typedef struct {
    uint8_t *p;
    size_t n, cap;
    bool overflow;
} writer;

static void put(writer *w, const void *src, size_t n)
{
    if (w->n + n > w->cap) {
        w->overflow = true;
        return;
    }
    memcpy(w->p + w->n, src, n);
    w->n += n;
}
static void put_u8(writer *w, uint8_t b) { put(w, &b, 1); }
static void put_be(writer *w, uint64_t v, int bytes)
{
    for (int i = bytes - 1; i >= 0; --i) put_u8(w, (uint8_t)(v >> (8 * i)));
}
static void put_key(writer *w, const char *key)
{
    const size_t len = strlen(key); /* every key is shorter than 32: fixstr */
    put_u8(w, (uint8_t)(0xA0u | len));
    put(w, key, len);
}
static void put_bool(writer *w, bool v) { put_u8(w, v ? 0xC3 : 0xC2); }
/* msgpack's smallest encoding of a non-negative integer, as msgpack-python chooses it. */
static void put_uint(writer *w, uint32_t v)
{
    if (v < 0x80u)
        put_u8(w, (uint8_t)v);
    else if (v <= 0xFFu) {
        put_u8(w, 0xCC);
        put_be(w, v, 1);
    } else if (v <= 0xFFFFu) {
        put_u8(w, 0xCD);
        put_be(w, v, 2);
    } else {
        put_u8(w, 0xCE);
        put_be(w, v, 4);
    }
}

int vi_udpmc_encode(const vi_can_frame *f, double timestamp_s, uint8_t *buf, size_t cap)
{
    if (!f || !buf) return VI_E_ARG;
    if (!vi_can_frame_valid(f)) return VI_E_MALFORMED;
    writer w = {buf, 0, cap, false};
    uint64_t ts_bits;
    memcpy(&ts_bits, &timestamp_s, sizeof ts_bits);
    put_u8(&w, 0x8B); /* fixmap, 11 entries */
    put_key(&w, "timestamp");
    put_u8(&w, 0xCB);
    put_be(&w, ts_bits, 8);
    put_key(&w, "arbitration_id");
    put_uint(&w, f->id);
    put_key(&w, "is_extended_id");
    put_bool(&w, f->flags & VI_CAN_FLAG_EXTENDED);
    put_key(&w, "is_remote_frame");
    put_bool(&w, false);
    put_key(&w, "is_error_frame");
    put_bool(&w, false);
    put_key(&w, "channel");
    put_u8(&w, 0xC0);
    put_key(&w, "dlc");
    put_uint(&w, f->len);
    put_key(&w, "data");
    put_u8(&w, 0xC4);
    put_u8(&w, f->len);
    put(&w, f->data, f->len);
    put_key(&w, "is_fd");
    put_bool(&w, f->flags & VI_CAN_FLAG_FD);
    put_key(&w, "bitrate_switch");
    put_bool(&w, f->flags & VI_CAN_FLAG_BRS);
    put_key(&w, "error_state_indicator");
    put_bool(&w, false);
    return w.overflow ? VI_E_ARG : (int)w.n;
}

/* ---- reader ---- */

typedef struct {
    const uint8_t *p;
    size_t n, at;
    bool bad;
} reader;

static bool take(reader *r, size_t n, const uint8_t **out)
{
    if (r->bad || n > r->n - r->at) {
        r->bad = true;
        return false;
    }
    *out = r->p + r->at;
    r->at += n;
    return true;
}
static uint64_t take_be(reader *r, size_t n)
{
    const uint8_t *b;
    uint64_t v = 0;
    if (!take(r, n, &b)) return 0;
    for (size_t i = 0; i < n; ++i) v = (v << 8) | b[i];
    return v;
}

/* One msgpack value of the kinds python-can's fields can hold. */
typedef enum { V_NIL, V_BOOL, V_UINT, V_NEGINT, V_FLOAT, V_STR, V_BIN } vkind;
typedef struct {
    vkind kind;
    uint64_t u;
    double f;
    const uint8_t *bytes;
    size_t len;
} value;

static bool read_value(reader *r, value *v)
{
    const uint64_t t = take_be(r, 1);
    if (r->bad) return false;
    *v = (value){0};
    if (t <= 0x7F) {
        v->kind = V_UINT;
        v->u = t;
        return true;
    }
    if (t >= 0xE0) {
        v->kind = V_NEGINT;
        return true;
    }
    if ((t & 0xE0) == 0xA0) {
        v->kind = V_STR;
        v->len = t & 0x1F;
        return take(r, v->len, &v->bytes);
    }
    switch (t) {
    case 0xC0: v->kind = V_NIL; return true;
    case 0xC2:
    case 0xC3:
        v->kind = V_BOOL;
        v->u = (t == 0xC3);
        return true;
    case 0xCC:
    case 0xCD:
    case 0xCE:
    case 0xCF:
        v->kind = V_UINT;
        v->u = take_be(r, (size_t)1 << (t - 0xCC));
        return !r->bad;
    case 0xD0:
    case 0xD1:
    case 0xD2:
    case 0xD3:
        v->kind = V_NEGINT;
        v->u = take_be(r, (size_t)1 << (t - 0xD0));
        if (r->bad) return false;
        { /* a signed encoding of a non-negative value is still a valid non-negative integer */
            const unsigned bits = 8u << (t - 0xD0);
            const bool negative = (v->u >> (bits - 1)) & 1u;
            if (!negative) v->kind = V_UINT;
        }
        return true;
    case 0xCA: {
        const uint32_t b = (uint32_t)take_be(r, 4);
        float f;
        memcpy(&f, &b, 4);
        v->kind = V_FLOAT;
        v->f = (double)f;
        return !r->bad;
    }
    case 0xCB: {
        const uint64_t b = take_be(r, 8);
        memcpy(&v->f, &b, 8);
        v->kind = V_FLOAT;
        return !r->bad;
    }
    case 0xD9:
    case 0xDA:
    case 0xDB:
        v->kind = V_STR;
        v->len = (size_t)take_be(r, (size_t)1 << (t - 0xD9));
        return take(r, v->len, &v->bytes);
    case 0xC4:
    case 0xC5:
    case 0xC6:
        v->kind = V_BIN;
        v->len = (size_t)take_be(r, (size_t)1 << (t - 0xC4));
        return take(r, v->len, &v->bytes);
    default: return false; /* arrays, maps, ext: no python-can field holds them */
    }
}

enum key { K_TIMESTAMP, K_ID, K_EXT, K_RTR, K_ERR, K_CHANNEL, K_DLC, K_DATA, K_FD, K_BRS, K_ESI, K_COUNT };
/* python-can's field names with their lengths, so that a key is matched without a strlen per name. */
#define KEY(name)             \
    {                         \
        name, sizeof name - 1 \
    }
static const struct {
    const char *name;
    size_t len;
} key_names[K_COUNT] = {KEY("timestamp"),
                        KEY("arbitration_id"),
                        KEY("is_extended_id"),
                        KEY("is_remote_frame"),
                        KEY("is_error_frame"),
                        KEY("channel"),
                        KEY("dlc"),
                        KEY("data"),
                        KEY("is_fd"),
                        KEY("bitrate_switch"),
                        KEY("error_state_indicator")};
#undef KEY

static int key_of(const value *k)
{
    if (k->kind != V_STR) return -1;
    for (int i = 0; i < K_COUNT; ++i)
        if (key_names[i].len == k->len && memcmp(key_names[i].name, k->bytes, k->len) == 0) return i;
    return -1;
}

/* python-can takes any truthy value for its bool fields, but we accept only what its encoder writes. */
static bool as_bool(const value *v, bool *out)
{
    if (v->kind != V_BOOL) return false;
    *out = v->u != 0;
    return true;
}

int vi_udpmc_decode(const uint8_t *buf, size_t n, vi_can_frame *f, double *timestamp_s)
{
    if (!buf || !f) return VI_E_ARG;
    reader r = {buf, n, 0, false};
    const uint64_t head = take_be(&r, 1);
    size_t entries;
    if (r.bad) return VI_E_MALFORMED;
    if ((head & 0xF0) == 0x80)
        entries = head & 0x0F;
    else if (head == 0xDE)
        entries = (size_t)take_be(&r, 2);
    else
        return VI_E_MALFORMED;

    value vals[K_COUNT] = {{0}};
    bool seen[K_COUNT] = {false};
    for (size_t i = 0; i < entries; ++i) {
        value k, v;
        if (!read_value(&r, &k) || !read_value(&r, &v)) return VI_E_MALFORMED;
        const int key = key_of(&k);
        if (key < 0 || seen[key]) return VI_E_MALFORMED;
        seen[key] = true;
        vals[key] = v;
    }
    if (r.at != n) return VI_E_MALFORMED; /* trailing bytes */
    if (!seen[K_ID] || !seen[K_DATA]) return VI_E_MALFORMED;

    bool ext = true, rtr = false, err = false, fd = false, brs = false, esi = false; /* python-can defaults */
    if ((seen[K_EXT] && !as_bool(&vals[K_EXT], &ext)) || (seen[K_RTR] && !as_bool(&vals[K_RTR], &rtr)) ||
        (seen[K_ERR] && !as_bool(&vals[K_ERR], &err)) || (seen[K_FD] && !as_bool(&vals[K_FD], &fd)) ||
        (seen[K_BRS] && !as_bool(&vals[K_BRS], &brs)) || (seen[K_ESI] && !as_bool(&vals[K_ESI], &esi)))
        return VI_E_MALFORMED;
    if (seen[K_TIMESTAMP] && vals[K_TIMESTAMP].kind != V_FLOAT && vals[K_TIMESTAMP].kind != V_UINT)
        return VI_E_MALFORMED;
    if (seen[K_CHANNEL] && vals[K_CHANNEL].kind != V_NIL && vals[K_CHANNEL].kind != V_STR &&
        vals[K_CHANNEL].kind != V_UINT)
        return VI_E_MALFORMED;

    const value *id = &vals[K_ID], *data = &vals[K_DATA];
    if (id->kind != V_UINT || id->u >= (ext ? (1u << 29) : (1u << 11))) return VI_E_MALFORMED;
    if (data->kind != V_BIN || data->len > VI_CAN_MAX_DATA) return VI_E_MALFORMED;
    if (seen[K_DLC] && (vals[K_DLC].kind != V_UINT || vals[K_DLC].u != data->len)) return VI_E_MALFORMED;
    if ((!fd && (data->len > 8 || brs || esi)) || (fd && !vi_can_fd_len_valid((unsigned)data->len)))
        return VI_E_MALFORMED;

    vi_can_frame out = {0};
    out.id = (uint32_t)id->u;
    out.len = (uint8_t)data->len;
    out.flags = (uint8_t)((fd ? VI_CAN_FLAG_FD : 0) | (brs ? VI_CAN_FLAG_BRS : 0) | (ext ? VI_CAN_FLAG_EXTENDED : 0));
    memcpy(out.data, data->bytes, data->len);
    if (timestamp_s) {
        const value *ts = &vals[K_TIMESTAMP];
        *timestamp_s = !seen[K_TIMESTAMP] ? 0.0 : (ts->kind == V_FLOAT ? ts->f : (double)ts->u);
    }
    if (rtr || err) return VI_E_UNSUPPORTED;
    *f = out;
    return VI_OK;
}
