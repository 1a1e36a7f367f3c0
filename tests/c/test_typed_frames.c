/* The typed frame layer generated from the DBC (build/gen/protocol/varimp_frames.h): a message packed from
 * its struct comes back through the frame guard with the same values (to the signal's resolution), a value
 * beyond a signal's range is refused by pack and saturated by clip, and the value tables are the DBC's. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "common/vi_error.h"
#include "protocol/frame_codec.h"
#include "protocol/varimp_frames.h"

static void test_joint_state_round_trip(void **state)
{
    (void)state;
    vi_joint_state_msg out = {.PlantMode = VI_JOINT_STATE_PLANT_MODE_GRAVITY_COMPENSATED_LOCKSTEP, .Step = 123456};
    for (int i = 0; i < 7; ++i) {
        out.Q[i] = 0.1 * (i + 1) - 0.35;
        out.Qd[i] = -0.2 * i;
        out.TauJ[i] = 1.5 * i;
    }
    vi_can_frame f;
    assert_int_equal(vi_joint_state_pack(&out, 7, &f), VI_OK);
    assert_int_equal(f.id, VI_JOINT_STATE_ID);
    vi_frame_rx rx;
    vi_frame_rx_init(&rx, 16, 8);
    const vi_dbc_message *m;
    double phys[VI_DBC_MAX_SIGNALS];
    assert_int_equal(vi_frame_accept(&rx, &f, &m, phys), VI_OK);
    assert_ptr_equal(m, &vi_dbc_messages[VI_MSG_JOINT_STATE]);
    vi_joint_state_msg in;
    vi_joint_state_read(phys, &in);
    assert_true(in.PlantMode == 6.0 && in.Step == 123456.0);
    for (int i = 0; i < 7; ++i) {
        assert_true(fabs(in.Q[i] - out.Q[i]) <= 0.5e-6 + 1e-12);       /* 1e-6 rad resolution */
        assert_true(fabs(in.Qd[i] - out.Qd[i]) <= 0.5e-5 + 1e-12);     /* 1e-5 rad/s */
        assert_true(fabs(in.TauJ[i] - out.TauJ[i]) <= 0.5e-2 + 1e-12); /* 0.01 Nm */
    }
}

static void test_out_of_range_is_refused_by_pack_and_saturated_by_clip(void **state)
{
    (void)state;
    vi_torque_command_msg tc = {.CmdMode = VI_TORQUE_COMMAND_CMD_MODE_TORQUE_OVER_GRAVITY, .StateStep = 1};
    tc.Tau[2] = 900.0; /* beyond the signal's 838.8607 Nm */
    vi_can_frame f;
    assert_int_equal(vi_torque_command_pack(&tc, 0, &f), VI_E_RANGE);
    tc.Tau[3] = NAN;
    vi_torque_command_clip(&tc);
    assert_true(tc.Tau[2] == 838.8607 && tc.Tau[3] == -838.8608); /* NaN to the lower end */
    assert_int_equal(vi_torque_command_pack(&tc, 0, &f), VI_OK);
}

static void test_value_tables_and_message_count(void **state)
{
    (void)state;
    assert_int_equal(VI_CTRL_STATUS_MODE_DAMPING, 3);
    assert_int_equal(VI_CTRL_STATUS_FAULTS_STATE_IMPLAUSIBLE, 256);
    assert_int_equal(VI_PLANT_STATUS_STATE_BRAKING, 2);
    assert_int_equal(VI_EMERGENCY_STOP_ACTIVE_STOP, 1);
    assert_int_equal(vi_dbc_message_count, VI_DBC_MESSAGE_COUNT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_joint_state_round_trip),
        cmocka_unit_test(test_out_of_range_is_refused_by_pack_and_saturated_by_clip),
        cmocka_unit_test(test_value_tables_and_message_count),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
