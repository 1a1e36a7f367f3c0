/* Authenticated frames (with --auth-key), AUTOSAR SecOC's scheme with the MAC in a frame of its own: every frame
 * of the protocol is followed by an AuthTag from its sender (varimp.dbc) carrying the freshness value and the first
 * 8 bytes of AES-128-CMAC(key, ProtectedId [2 LE] | the frame's len bytes | Session [4 LE] | Count [4 LE]).
 * JointState's 64 bytes are full, so the MAC cannot ride inside the frames as SecOC's profiles put it; a tag of its
 * own keeps every frame's layout and lets a node without the key read the bus (it ignores the tags).
 *
 *   freshness   Session << 32 | Count. The plant draws Session at its start (the arm's master: it owns the steps);
 *               the controller and the tools take it from the first authentic JointState they hear and keep it for
 *               their life. Count rises with every frame a sender sends under one ID; a sender that is not the plant
 *               starts at the Count of the latest authentic JointState, so a restarted controller or tool is ahead
 *               of everything its predecessor sent without any state kept between runs.
 *   receiver    holds a frame until its tag (one slot per message), then: MAC (a forgery, or the held frame is not
 *               the one the tag is for: VI_E_AUTH), Session (another run's recording: VI_E_FRESH), Count above the
 *               last taken for that ID (a replay within the run: VI_E_FRESH), and only then the frame's own guard
 *               (rolling counter, decoding). Either refusal is counted like a bad CRC and the node's rules for a
 *               refused frame apply (a refused state is a missed cycle, a refused command the watchdog's).
 *   stop        an EmergencyStop with Active = 1 acts at once, tag or not, and is counted as unauthenticated:
 *               stopping must stay possible for anyone on the bus. A release (Active = 0) waits for a valid tag.
 *   restart     the plant's restart is a new Session: the controller and tools must restart too (they refuse the
 *               new Session as they refuse a recording). A lost frame or tag loses that frame only; a later Count
 *               is taken.
 *   limits      one Session carries 2^32 frames per ID (49.7 days at 1 kHz); a MAC of 64 bits leaves a forger 2^-64
 *               per try, ~5e-17 per second at 1,000 tries a second. Not against a node that floods or overwrites
 *               frames (a denial of service, which any node on a CAN bus can do).
 * Pure, no allocation, no I/O (the key file and the Session's random draw are the programs'). */
#ifndef VI_FRAME_AUTH_H
#define VI_FRAME_AUTH_H

#include <stdint.h>

#include "io/can_frame.h"
#include "protocol/cmac.h"
#include "protocol/frame_codec.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_AUTH_MAC_BYTES = 8, VI_AUTH_MAC_INPUT_MAX = 2 + VI_CAN_MAX_DATA + 8 };

typedef enum {
    VI_AUTH_OWN_SESSION = 0,  /* the plant: its Session, drawn at start */
    VI_AUTH_ADOPT_SESSION = 1 /* controller, tools: the Session of the first authentic JointState */
} vi_auth_role;

typedef struct vi_frame_auth_stats {
    uint64_t tags_ok;       /* frames authenticated */
    uint64_t bad_mac;       /* tags whose MAC fails, or that find no held frame of theirs */
    uint64_t stale;         /* authentic tags of another Session, or with a Count already taken (replays) */
    uint64_t unauth_stops;  /* EmergencyStop Active = 1 frames that acted before (or without) their tag */
    uint64_t overwritten;   /* held frames replaced by the next frame of their ID before their tag came */
    uint64_t tags_unneeded; /* authentic tags of a stop that had already acted */
} vi_frame_auth_stats;

typedef struct vi_frame_auth_held {
    vi_can_frame f;
    uint8_t waiting; /* f waits for its tag */
    uint8_t acted;   /* f was a stop that acted at once */
} vi_frame_auth_held;

typedef struct vi_frame_auth {
    vi_cmac cmac;
    vi_auth_role role;
    int has_session;
    uint32_t session;
    uint32_t plant_count;                     /* Count of the latest authentic JointState (and ours, the plant's) */
    uint32_t tx_count[VI_FRAME_MAX_MESSAGES]; /* the last Count sent per message */
    uint32_t rx_count[VI_FRAME_MAX_MESSAGES]; /* the last Count taken per message */
    uint8_t rx_seen[VI_FRAME_MAX_MESSAGES];   /* a Count was taken for it */
    uint8_t tag_counter;                      /* the AuthTag frames' own rolling counter */
    vi_frame_auth_held held[VI_FRAME_MAX_MESSAGES];
    vi_frame_auth_stats stats;
} vi_frame_auth;

/* role OWN: session is ours (the plant's draw); ADOPT: session is ignored until a JointState brings it. */
void vi_frame_auth_init(vi_frame_auth *a, const uint8_t key[VI_AES128_KEY], vi_auth_role role, uint32_t session);

/* The first VI_AUTH_MAC_BYTES of the CMAC over a frame with this freshness (for the tag and its check). */
void vi_frame_auth_mac(const vi_cmac *c, const vi_can_frame *f, uint32_t session, uint32_t count,
                       uint8_t mac[VI_AUTH_MAC_BYTES]);

/* The AuthTag for frame f, which goes out right after it: VI_OK, or VI_E_AUTH when there is no Session yet (an
 * adopting node before the first JointState) or the Count is exhausted. */
int vi_frame_auth_tag(vi_frame_auth *a, const vi_can_frame *f, vi_can_frame *tag);

/* in[n] with each frame followed by its tag into out[2n] (out_max >= 2n); *n_out the frames to send. VI_OK, or
 * what vi_frame_auth_tag refused (nothing written then). */
int vi_frame_auth_seal(vi_frame_auth *a, const vi_can_frame *in, int n, vi_can_frame *out, int out_max, int *n_out);

/* Frame f of message index i passed its length and CRC (vi_frame_accept's part). VI_E_PENDING when it is held for
 * its tag; VI_OK when it is a stop that acts at once (it bypasses the rolling counter too: repeating a stop is
 * harmless, and a forger's counters must not hold a real stop back). */
int vi_frame_auth_on_frame(vi_frame_auth *a, int i, const vi_can_frame *f);

/* An AuthTag that passed its length and CRC: VI_OK with *held the frame it authenticates (its message index in
 * *i), VI_E_PENDING when it authenticates a stop that already acted, VI_E_AUTH or VI_E_FRESH (refused; *i the
 * message it names, -1 when it names none). */
int vi_frame_auth_on_tag(vi_frame_auth *a, const vi_can_frame *tag, const vi_can_frame **held, int *i);

/* Why nothing from the peers was authenticated yet, for a program's error: VI_E_AUTH when tags failed their MAC
 * (a peer has another key), VI_E_PENDING when frames were replaced while waiting for tags that never came (a peer
 * without --auth-key), VI_OK when neither (or something was authenticated). */
int vi_frame_auth_start_verdict(const vi_frame_auth *a);

#ifdef __cplusplus
}
#endif
#endif
