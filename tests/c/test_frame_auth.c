/* Authenticated frames (frame_auth.h) between a plant's and a controller's frame layer, hand-built cases: the
 * session taken from the first state, a forged MAC, a replay within the run and a recording of another run, a stop
 * that acts without its tag while a release needs one, a restarted controller, a peer with another key or none.
 * The MAC itself against Python's cryptography: tests/py/test_frame_auth.py. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "protocol/frame_auth.h"
#include "protocol/varimp_frames.h"

static const uint8_t KEY[16] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
static const uint8_t OTHER_KEY[16] = {16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1};

typedef struct node {
    vi_frame_auth auth;
    vi_frame_rx rx;
    uint8_t counter; /* the frames' own rolling counter */
} node;

static void node_init(node *n, const uint8_t *key, vi_auth_role role, uint32_t session)
{
    vi_frame_auth_init(&n->auth, key, role, session);
    vi_frame_rx_init(&n->rx, 16, 8);
    n->rx.auth = &n->auth;
    n->counter = 0;
}

static vi_can_frame state_frame(node *n, double step)
{
    vi_joint_state_msg js;
    memset(&js, 0, sizeof js);
    js.Step = step;
    js.Q[0] = 1e-3 * step;
    vi_can_frame f;
    assert_int_equal(vi_joint_state_pack(&js, n->counter++, &f), VI_OK);
    return f;
}

static vi_can_frame command_frame(node *n, double step, double tau1)
{
    vi_torque_command_msg tc;
    memset(&tc, 0, sizeof tc);
    tc.StateStep = step;
    tc.Tau[0] = tau1;
    tc.CmdMode = 1;
    vi_can_frame f;
    assert_int_equal(vi_torque_command_pack(&tc, n->counter++, &f), VI_OK);
    return f;
}

static vi_can_frame stop_frame(node *n, int active)
{
    const vi_emergency_stop_msg es = {.Source = 3, .Reason = 1, .Active = active};
    vi_can_frame f;
    assert_int_equal(vi_emergency_stop_pack(&es, n->counter++, &f), VI_OK);
    return f;
}

static vi_can_frame tag_of(node *n, const vi_can_frame *f)
{
    vi_can_frame tag;
    assert_int_equal(vi_frame_auth_tag(&n->auth, f, &tag), VI_OK);
    return tag;
}

/* f then tag into rx: the frame waits, the tag's verdict is returned with its message and values */
static int deliver(node *rx, const vi_can_frame *f, const vi_can_frame *tag, const vi_dbc_message **m, double *v)
{
    *m = NULL;
    assert_int_equal(vi_frame_accept(&rx->rx, f, m, v), VI_E_PENDING);
    return vi_frame_accept(&rx->rx, tag, m, v);
}

/* the plant says step k, the controller takes it (and with the first, the session) */
static void state_to(node *plant, node *ctrl, double k)
{
    const vi_can_frame js = state_frame(plant, k);
    const vi_can_frame tag = tag_of(plant, &js);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    assert_int_equal(deliver(ctrl, &js, &tag, &m, v), VI_OK);
    assert_ptr_equal(m, &vi_dbc_messages[VI_MSG_JOINT_STATE]);
    vi_joint_state_msg got;
    vi_joint_state_read(v, &got);
    assert_true(got.Step == k);
}

/* a plant with session and a controller that took it from the plant's first state */
static void connected(node *plant, node *ctrl, uint32_t session)
{
    node_init(plant, KEY, VI_AUTH_OWN_SESSION, session);
    node_init(ctrl, KEY, VI_AUTH_ADOPT_SESSION, 0);
    state_to(plant, ctrl, 0);
}

static void test_the_session_comes_with_the_first_state(void **state)
{
    (void)state;
    node plant, ctrl;
    node_init(&plant, KEY, VI_AUTH_OWN_SESSION, 0xC0FFEE01u);
    node_init(&ctrl, KEY, VI_AUTH_ADOPT_SESSION, 0);
    vi_can_frame tag;
    const vi_can_frame early = command_frame(&ctrl, 0, 1.0);
    assert_int_equal(vi_frame_auth_tag(&ctrl.auth, &early, &tag), VI_E_AUTH); /* nothing to say before a state */
    state_to(&plant, &ctrl, 0);
    assert_true(ctrl.auth.has_session);
    assert_int_equal(ctrl.auth.session, 0xC0FFEE01u);
    const vi_can_frame tc = command_frame(&ctrl, 0, 2.5);
    const vi_can_frame tc_tag = tag_of(&ctrl, &tc);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    assert_int_equal(deliver(&plant, &tc, &tc_tag, &m, v), VI_OK);
    assert_ptr_equal(m, &vi_dbc_messages[VI_MSG_TORQUE_COMMAND]);
    vi_torque_command_msg got;
    vi_torque_command_read(v, &got);
    assert_float_equal(got.Tau[0], 2.5, 1e-3);
    assert_int_equal(plant.auth.stats.tags_ok, 1);
    assert_int_equal(plant.rx.stats.accepted, 1);
}

static void test_a_forged_mac_is_refused_and_named(void **state)
{
    (void)state;
    node plant, ctrl;
    connected(&plant, &ctrl, 7);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    /* one bit of the MAC, then one bit of the payload after the tag was made (CRC made good again) */
    vi_can_frame tc = command_frame(&ctrl, 0, 1.0), tag = tag_of(&ctrl, &tc);
    tag.data[16] ^= 0x01u;
    vi_frame_seal(&tag, tag.data[2]);
    assert_int_equal(deliver(&plant, &tc, &tag, &m, v), VI_E_AUTH);
    assert_ptr_equal(m, &vi_dbc_messages[VI_MSG_TORQUE_COMMAND]); /* the node answers it as a refused command */
    tc = command_frame(&ctrl, 0, 1.0);
    tag = tag_of(&ctrl, &tc);
    tc.data[10] ^= 0x80u;
    vi_frame_seal(&tc, tc.data[2]);
    assert_int_equal(deliver(&plant, &tc, &tag, &m, v), VI_E_AUTH);
    /* a tag alone finds no frame of its own */
    tc = command_frame(&ctrl, 0, 1.0);
    tag = tag_of(&ctrl, &tc);
    assert_int_equal(vi_frame_accept(&plant.rx, &tag, &m, v), VI_E_AUTH);
    assert_int_equal(plant.auth.stats.bad_mac, 3);
    assert_int_equal(plant.rx.stats.bad_auth, 3);
    assert_int_equal(vi_frame_rx_refused(&plant.rx.stats), 3);
    assert_int_equal(plant.rx.stats.accepted, 0);
    /* the next genuine pair is taken */
    tc = command_frame(&ctrl, 0, 1.0);
    tag = tag_of(&ctrl, &tc);
    assert_int_equal(deliver(&plant, &tc, &tag, &m, v), VI_OK);
}

static void test_a_replay_within_the_run_is_refused(void **state)
{
    (void)state;
    node plant, ctrl;
    connected(&plant, &ctrl, 7);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    const vi_can_frame tc = command_frame(&ctrl, 0, 1.0), tag = tag_of(&ctrl, &tc);
    assert_int_equal(deliver(&plant, &tc, &tag, &m, v), VI_OK);
    assert_int_equal(deliver(&plant, &tc, &tag, &m, v), VI_E_FRESH);
    /* 300 pairs later (the rolling counter has wrapped past it) still refused: the Count is 32 bits */
    for (int k = 1; k <= 300; ++k) {
        state_to(&plant, &ctrl, k);
        const vi_can_frame f = command_frame(&ctrl, k, 1.0), t = tag_of(&ctrl, &f);
        assert_int_equal(deliver(&plant, &f, &t, &m, v), VI_OK);
    }
    assert_int_equal(deliver(&plant, &tc, &tag, &m, v), VI_E_FRESH);
    assert_int_equal(plant.auth.stats.stale, 2);
}

static void test_another_runs_recording_is_refused(void **state)
{
    (void)state;
    node old_plant, old_ctrl, plant, ctrl;
    node_init(&old_plant, KEY, VI_AUTH_OWN_SESSION, 1111);
    node_init(&old_ctrl, KEY, VI_AUTH_ADOPT_SESSION, 0);
    node_init(&plant, KEY, VI_AUTH_OWN_SESSION, 2222);
    node_init(&ctrl, KEY, VI_AUTH_ADOPT_SESSION, 0);
    /* the recording: the old run's states and commands, with far more frames than the new run has sent */
    vi_can_frame rec_js[50], rec_js_tag[50], rec_tc[50], rec_tc_tag[50];
    for (int k = 0; k < 50; ++k) {
        rec_js[k] = state_frame(&old_plant, k);
        rec_js_tag[k] = tag_of(&old_plant, &rec_js[k]);
        if (k == 0) {
            const vi_dbc_message *m;
            double v[VI_DBC_MAX_SIGNALS];
            assert_int_equal(deliver(&old_ctrl, &rec_js[0], &rec_js_tag[0], &m, v), VI_OK);
        }
        rec_tc[k] = command_frame(&old_ctrl, k, 20.0);
        rec_tc_tag[k] = tag_of(&old_ctrl, &rec_tc[k]);
    }
    state_to(&plant, &ctrl, 0);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    for (int k = 0; k < 50; ++k) {
        assert_int_equal(deliver(&plant, &rec_tc[k], &rec_tc_tag[k], &m, v), VI_E_FRESH); /* to the plant */
        assert_int_equal(deliver(&ctrl, &rec_js[k], &rec_js_tag[k], &m, v), VI_E_FRESH);  /* to the controller */
    }
    assert_int_equal(plant.rx.stats.accepted, 0);
    assert_int_equal(ctrl.auth.session, 2222u); /* the controller keeps the session it took */
}

static void test_a_stop_acts_without_its_tag_a_release_needs_one(void **state)
{
    (void)state;
    node plant, ctrl, rogue, tool;
    node_init(&plant, KEY, VI_AUTH_OWN_SESSION, 7);
    node_init(&ctrl, KEY, VI_AUTH_ADOPT_SESSION, 0);
    node_init(&rogue, OTHER_KEY, VI_AUTH_OWN_SESSION, 7); /* knows the session (it is on the wire), not the key */
    node_init(&tool, KEY, VI_AUTH_ADOPT_SESSION, 0);
    state_to(&plant, &ctrl, 0);
    state_to(&plant, &tool, 1);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    vi_emergency_stop_msg es;
    /* the rogue's stop, without a tag: it acts, counted as unauthenticated, whatever its rolling counter */
    rogue.counter = 200;
    const vi_can_frame stop = stop_frame(&rogue, 1);
    assert_int_equal(vi_frame_accept(&plant.rx, &stop, &m, v), VI_OK);
    vi_emergency_stop_read(v, &es);
    assert_true(es.Active == 1);
    assert_int_equal(plant.auth.stats.unauth_stops, 1);
    /* its release: without a tag it waits forever, with its own tag it fails */
    const vi_can_frame release = stop_frame(&rogue, 0), forged = tag_of(&rogue, &release);
    assert_int_equal(vi_frame_accept(&plant.rx, &release, &m, v), VI_E_PENDING);
    assert_int_equal(vi_frame_accept(&plant.rx, &forged, &m, v), VI_E_AUTH);
    /* a key holder's release is taken; its stop's tag, after the stop acted, delivers nothing twice */
    const vi_can_frame tool_stop = stop_frame(&tool, 1), tool_stop_tag = tag_of(&tool, &tool_stop);
    assert_int_equal(vi_frame_accept(&plant.rx, &tool_stop, &m, v), VI_OK);
    assert_int_equal(vi_frame_accept(&plant.rx, &tool_stop_tag, &m, v), VI_E_PENDING);
    assert_int_equal(plant.auth.stats.tags_unneeded, 1);
    const vi_can_frame ok_release = stop_frame(&tool, 0), ok_tag = tag_of(&tool, &ok_release);
    assert_int_equal(deliver(&plant, &ok_release, &ok_tag, &m, v), VI_OK);
    vi_emergency_stop_read(v, &es);
    assert_true(es.Active == 0);
    assert_int_equal(plant.auth.stats.unauth_stops, 2);
}

static void test_a_restarted_controller_is_ahead_of_its_predecessor(void **state)
{
    (void)state;
    node plant, first, second;
    node_init(&plant, KEY, VI_AUTH_OWN_SESSION, 99);
    node_init(&first, KEY, VI_AUTH_ADOPT_SESSION, 0);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    for (int k = 0; k < 40; ++k) {
        state_to(&plant, &first, k);
        vi_can_frame tc = command_frame(&first, k, 1.0), tag = tag_of(&first, &tc);
        assert_int_equal(deliver(&plant, &tc, &tag, &m, v), VI_OK);
    }
    node_init(&second, KEY, VI_AUTH_ADOPT_SESSION, 0); /* no state kept: it starts from the bus */
    state_to(&plant, &second, 40);
    second.counter = first.counter; /* the plant's rolling counter guard follows one sender per ID */
    vi_can_frame tc = command_frame(&second, 40, 1.0), tag = tag_of(&second, &tc);
    assert_int_equal(deliver(&plant, &tc, &tag, &m, v), VI_OK);
    assert_true(second.auth.tx_count[VI_MSG_TORQUE_COMMAND] > first.auth.tx_count[VI_MSG_TORQUE_COMMAND]);
}

static void test_a_peer_with_another_key_or_none_is_told_apart(void **state)
{
    (void)state;
    node plant, ctrl, stranger;
    node_init(&plant, KEY, VI_AUTH_OWN_SESSION, 5);
    node_init(&ctrl, OTHER_KEY, VI_AUTH_ADOPT_SESSION, 0);
    node_init(&stranger, KEY, VI_AUTH_ADOPT_SESSION, 0);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    assert_int_equal(vi_frame_auth_start_verdict(&ctrl.auth), VI_OK);
    for (int k = 0; k < 3; ++k) {
        const vi_can_frame js = state_frame(&plant, k), tag = tag_of(&plant, &js);
        assert_int_equal(deliver(&ctrl, &js, &tag, &m, v), VI_E_AUTH);
        assert_ptr_equal(m, &vi_dbc_messages[VI_MSG_JOINT_STATE]);
        /* and a plant without a key: its states come without tags */
        const vi_can_frame bare = state_frame(&plant, k);
        assert_int_equal(vi_frame_accept(&stranger.rx, &bare, &m, v), VI_E_PENDING);
    }
    assert_false(ctrl.auth.has_session);
    assert_int_equal(vi_frame_auth_start_verdict(&ctrl.auth), VI_E_AUTH);
    assert_int_equal(vi_frame_auth_start_verdict(&stranger.auth), VI_E_PENDING);
    assert_int_equal(stranger.auth.stats.overwritten, 2);
}

static void test_a_seal_is_all_or_nothing(void **state)
{
    (void)state;
    node plant;
    node_init(&plant, KEY, VI_AUTH_OWN_SESSION, 5);
    vi_can_frame in[2] = {state_frame(&plant, 0), state_frame(&plant, 1)}, out[4];
    int n = 0;
    in[1].id = 0x555; /* no message of the DBC */
    assert_int_equal(vi_frame_auth_seal(&plant.auth, in, 2, out, 4, &n), VI_E_AUTH);
    assert_int_equal(plant.auth.tx_count[VI_MSG_JOINT_STATE], 0);
    assert_int_equal(plant.auth.tag_counter, 0);
    assert_int_equal(vi_frame_auth_seal(&plant.auth, in, 2, out, 3, &n), VI_E_ARG);
    in[1] = state_frame(&plant, 1);
    assert_int_equal(vi_frame_auth_seal(&plant.auth, in, 2, out, 4, &n), VI_OK);
    assert_int_equal(n, 4);
    assert_int_equal(out[1].id, VI_AUTH_TAG_ID);
    assert_memory_equal(&out[2], &in[1], sizeof in[1]);
    vi_auth_tag_msg t;
    double v[VI_DBC_MAX_SIGNALS];
    assert_int_equal(vi_dbc_messages[VI_MSG_AUTH_TAG].unpack(v, out[3].data, out[3].len), VI_OK);
    vi_auth_tag_read(v, &t);
    assert_true(t.Count == 2 && t.Session == 5 && t.ProtectedId == VI_JOINT_STATE_ID);
}

static void test_without_a_key_tags_are_read_from_every_sender(void **state)
{
    (void)state;
    node plant, ctrl;
    node_init(&plant, KEY, VI_AUTH_OWN_SESSION, 5);
    node_init(&ctrl, KEY, VI_AUTH_ADOPT_SESSION, 0);
    state_to(&plant, &ctrl, 0);
    vi_frame_rx monitor;
    vi_frame_rx_init(&monitor, 16, 8);
    const vi_dbc_message *m;
    double v[VI_DBC_MAX_SIGNALS];
    for (int k = 1; k < 20; ++k) {
        const vi_can_frame js = state_frame(&plant, k), js_tag = tag_of(&plant, &js);
        const vi_can_frame tc = command_frame(&ctrl, k, 0.5), tc_tag = tag_of(&ctrl, &tc);
        const vi_can_frame *seq[4] = {&js, &js_tag, &tc, &tc_tag};
        for (int i = 0; i < 4; ++i) assert_int_equal(vi_frame_accept(&monitor, seq[i], &m, v), VI_OK);
    }
    assert_int_equal(monitor.stats.bad_counter, 0);
    assert_int_equal(monitor.stats.accepted, 76);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_session_comes_with_the_first_state),
        cmocka_unit_test(test_a_forged_mac_is_refused_and_named),
        cmocka_unit_test(test_a_replay_within_the_run_is_refused),
        cmocka_unit_test(test_another_runs_recording_is_refused),
        cmocka_unit_test(test_a_stop_acts_without_its_tag_a_release_needs_one),
        cmocka_unit_test(test_a_restarted_controller_is_ahead_of_its_predecessor),
        cmocka_unit_test(test_a_peer_with_another_key_or_none_is_told_apart),
        cmocka_unit_test(test_a_seal_is_all_or_nothing),
        cmocka_unit_test(test_without_a_key_tags_are_read_from_every_sender),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
