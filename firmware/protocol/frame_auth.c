#include "protocol/frame_auth.h"

#include <string.h>

#include "common/vi_error.h"
#include "protocol/varimp_frames.h"

static void put_le(uint8_t *p, uint32_t v, int n)
{
    for (int b = 0; b < n; ++b) p[b] = (uint8_t)(v >> (8 * b));
}

static uint32_t get_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

void vi_frame_auth_init(vi_frame_auth *a, const uint8_t key[VI_AES128_KEY], vi_auth_role role, uint32_t session)
{
    memset(a, 0, sizeof *a);
    vi_cmac_init(&a->cmac, key);
    a->role = role;
    a->has_session = role == VI_AUTH_OWN_SESSION;
    a->session = a->has_session ? session : 0;
}

void vi_frame_auth_mac(const vi_cmac *c, const vi_can_frame *f, uint32_t session, uint32_t count,
                       uint8_t mac[VI_AUTH_MAC_BYTES])
{
    uint8_t msg[VI_AUTH_MAC_INPUT_MAX];
    put_le(msg, f->id, 2);
    memcpy(msg + 2, f->data, f->len);
    put_le(msg + 2 + f->len, session, 4);
    put_le(msg + 6 + f->len, count, 4);
    uint8_t full[VI_AES_BLOCK];
    vi_cmac_compute(c, msg, (size_t)f->len + 10u, full);
    memcpy(mac, full, VI_AUTH_MAC_BYTES);
}

static int message_index(uint32_t id)
{
    const vi_dbc_message *m = vi_dbc_find(id);
    return m && id != VI_AUTH_TAG_ID ? (int)(m - vi_dbc_messages) : -1;
}

int vi_frame_auth_tag(vi_frame_auth *a, const vi_can_frame *f, vi_can_frame *tag)
{
    const int i = message_index(f->id);
    if (i < 0 || !a->has_session) return VI_E_AUTH;
    /* not the plant: no lower than the bus's clock, so a restarted sender is ahead of its predecessor */
    uint32_t count = a->tx_count[i] + 1u;
    if (a->role == VI_AUTH_ADOPT_SESSION && count < a->plant_count) count = a->plant_count;
    if (count == 0u) return VI_E_AUTH; /* the Session's counts are used up */
    uint8_t mac[VI_AUTH_MAC_BYTES];
    vi_frame_auth_mac(&a->cmac, f, a->session, count, mac);
    const vi_auth_tag_msg t = {.ProtectedCounter = f->data[2],
                               .ProtectedId = (double)f->id,
                               .Session = (double)a->session,
                               .Count = (double)count,
                               .MacLo = (double)get_le32(mac),
                               .MacHi = (double)get_le32(mac + 4)};
    const int rc = vi_auth_tag_pack(&t, a->tag_counter, tag);
    if (rc != VI_OK) return rc;
    a->tag_counter++;
    a->tx_count[i] = count;
    if (a->role == VI_AUTH_OWN_SESSION && f->id == VI_JOINT_STATE_ID) a->plant_count = count;
    return VI_OK;
}

int vi_frame_auth_seal(vi_frame_auth *a, const vi_can_frame *in, int n, vi_can_frame *out, int out_max, int *n_out)
{
    if (n < 0 || 2 * n > out_max) return VI_E_ARG;
    uint32_t tx_count[VI_FRAME_MAX_MESSAGES]; /* nothing written when a frame is refused: the counts as they were */
    memcpy(tx_count, a->tx_count, sizeof tx_count);
    const uint8_t tag_counter = a->tag_counter;
    const uint32_t plant_count = a->plant_count;
    for (int k = 0; k < n; ++k) {
        const int rc = vi_frame_auth_tag(a, &in[k], &out[2 * k + 1]);
        if (rc != VI_OK) {
            memcpy(a->tx_count, tx_count, sizeof tx_count);
            a->tag_counter = tag_counter;
            a->plant_count = plant_count;
            return rc;
        }
        out[2 * k] = in[k];
    }
    *n_out = 2 * n;
    return VI_OK;
}

static int is_stop(const vi_can_frame *f)
{
    double v[VI_DBC_MAX_SIGNALS];
    if (f->id != VI_EMERGENCY_STOP_ID || vi_dbc_messages[VI_MSG_EMERGENCY_STOP].unpack(v, f->data, f->len) != VI_OK)
        return 0;
    vi_emergency_stop_msg es;
    vi_emergency_stop_read(v, &es);
    return es.Active >= 0.5;
}

int vi_frame_auth_on_frame(vi_frame_auth *a, int i, const vi_can_frame *f)
{
    vi_frame_auth_held *h = &a->held[i];
    if (h->waiting && !h->acted) a->stats.overwritten++;
    h->f = *f;
    h->waiting = 1;
    h->acted = (uint8_t)is_stop(f);
    if (!h->acted) return VI_E_PENDING;
    a->stats.unauth_stops++;
    return VI_OK;
}

/* Session and Count of an authentic tag for message i: VI_OK (taken), or VI_E_FRESH */
static int take_freshness(vi_frame_auth *a, int i, uint32_t session, uint32_t count)
{
    if (!a->has_session) {
        if (vi_dbc_messages[i].id != VI_JOINT_STATE_ID) return VI_E_FRESH; /* the Session comes with a state */
        a->session = session;
        a->has_session = 1;
    }
    if (session != a->session || (a->rx_seen[i] && count <= a->rx_count[i])) return VI_E_FRESH;
    a->rx_seen[i] = 1;
    a->rx_count[i] = count;
    if (vi_dbc_messages[i].id == VI_JOINT_STATE_ID && count > a->plant_count) a->plant_count = count;
    return VI_OK;
}

int vi_frame_auth_start_verdict(const vi_frame_auth *a)
{
    if (a->stats.tags_ok > 0) return VI_OK;
    if (a->stats.bad_mac > 0) return VI_E_AUTH;
    return a->stats.overwritten > 0 ? VI_E_PENDING : VI_OK;
}

int vi_frame_auth_on_tag(vi_frame_auth *a, const vi_can_frame *tag, const vi_can_frame **held, int *i_out)
{
    double v[VI_DBC_MAX_SIGNALS];
    vi_auth_tag_msg t;
    *i_out = -1;
    if (vi_dbc_messages[VI_MSG_AUTH_TAG].unpack(v, tag->data, tag->len) != VI_OK) {
        a->stats.bad_mac++;
        return VI_E_AUTH;
    }
    vi_auth_tag_read(v, &t);
    const int i = message_index((uint32_t)t.ProtectedId);
    *i_out = i;
    vi_frame_auth_held *h = i >= 0 ? &a->held[i] : NULL;
    if (!h || !h->waiting || h->f.data[2] != (uint8_t)t.ProtectedCounter) {
        a->stats.bad_mac++;
        return VI_E_AUTH;
    }
    uint8_t mac[VI_AUTH_MAC_BYTES];
    vi_frame_auth_mac(&a->cmac, &h->f, (uint32_t)t.Session, (uint32_t)t.Count, mac);
    h->waiting = 0;
    if ((get_le32(mac) ^ (uint32_t)t.MacLo) | (get_le32(mac + 4) ^ (uint32_t)t.MacHi)) {
        a->stats.bad_mac++;
        return VI_E_AUTH;
    }
    if (take_freshness(a, i, (uint32_t)t.Session, (uint32_t)t.Count) != VI_OK) {
        a->stats.stale++;
        return VI_E_FRESH;
    }
    a->stats.tags_ok++;
    if (h->acted) {
        a->stats.tags_unneeded++;
        return VI_E_PENDING;
    }
    *held = &h->f;
    return VI_OK;
}
