"""The robot link (sim_plant/bridge/robot_link.c, loaded as varimp-franka loads it): the plant's node and guard
for a real arm's cycle, driven through scripted frames and checked against hand counts: a command answers only
its own step, a missed answer ramps the torque toward zero at the rate limit, the watchdog brakes after its
steps, an EmergencyStop brakes and Active = 0 releases, a command beyond a torque limit is refused and latches,
and the frames it sends decode with cantools from the DBC."""

import math

import pytest

from varimp_tools import panda, protocol
from varimp_tools.robot_link import BRAKED, COMMAND, FRAME_COMMAND, FRAME_ESTOP, START, LinkError, RobotLink

DB = protocol.load_dbc()
TAU_MAX = [87.0] * 4 + [12.0] * 3
RATE, DT = 1000.0, 1e-3


def link(watchdog_s=3e-3):
    return RobotLink(TAU_MAX, RATE, DT, watchdog_s, budget_s=6e-4, startup_s=1.0, repeat_s=0.01)


def command(step, tau, counter, mode=1):
    m = DB.get_message_by_name("TorqueCommand")
    values = {"CmdMode": mode, "StateStep": step, **{f"Tau{i + 1}": t for i, t in enumerate(tau)}}
    return m.frame_id, protocol.encode(DB, "TorqueCommand", values, counter), True


def estop(active, counter):
    m = DB.get_message_by_name("EmergencyStop")
    return m.frame_id, protocol.encode(DB, "EmergencyStop", {"Source": 3, "Active": active}, counter), False


def step(lnk, k, *frames):
    """Step k with these frames in its wait: (what each frame was, answered, torque, braked)."""
    lnk.begin(k, 0.0)
    whats = [lnk.on_frame(*f)[0] for f in frames]
    if not frames or not lnk.answered(k):
        lnk.on_silence(float("nan"))
    lnk.end(0.0)
    tau, braked = lnk.torque()
    return whats, lnk.answered(k), tau, braked


def started(tau=(1.0, 0, 0, 0, 0, 0, 0)):
    lnk = link()
    assert lnk.begin(0, 0.0) == START
    assert lnk.on_frame(*command(0, tau, 0)) == (FRAME_COMMAND, True)
    assert lnk.end(0.0)
    return lnk


def test_a_command_answers_only_its_own_step():
    lnk = started()
    assert lnk.begin(1, 0.0) == COMMAND
    assert lnk.on_frame(*command(0, [1.5] + [0] * 6, 1)) == (FRAME_COMMAND, False)  # stale: for step 0
    assert not lnk.answered(1)
    assert lnk.on_frame(*command(1, [1.5] + [0] * 6, 2)) == (FRAME_COMMAND, True)
    lnk.end(0.0)
    assert lnk.answered(1) and lnk.torque() == ([1.5] + [0.0] * 6, False)


def test_a_missed_answer_ramps_toward_zero_at_the_rate_limit():
    lnk = started()
    counter = 1
    for k in range(1, 6):  # 5 Nm on joint 1 reached at 1 Nm per step (the guard's own rate limit)
        assert step(lnk, k, command(k, [float(k)] + [0] * 6, counter))[1]
        counter += 1
    whats, answered, tau, braked = step(lnk, 6)  # no answer: 5 -> 4 Nm (1000 Nm/s x 1 ms)
    assert not answered and not braked and tau[0] == pytest.approx(5.0 - RATE * DT)
    _, _, tau, braked = step(lnk, 7)
    assert tau[0] == pytest.approx(3.0) and not braked


def test_the_watchdog_brakes_after_its_steps_and_the_torque_keeps_ramping():
    lnk = started()
    assert step(lnk, 1, command(1, [1.0] + [0] * 6, 1))[1]
    brakes = [step(lnk, k)[3] for k in range(2, 6)]
    assert brakes == [False, False, True, True]  # 3 steps (3 ms) without an accepted command
    assert lnk.begin(6, 0.0) == BRAKED
    assert protocol.bit_names(protocol.values(DB, "PlantStatus", "Faults"), lnk.faults()) == ["WATCHDOG"]


def test_an_emergency_stop_brakes_and_active_0_releases():
    lnk = started()
    whats, _, tau, braked = step(lnk, 1, estop(1, 0), command(1, [1.0] + [0] * 6, 1))
    assert whats == [FRAME_ESTOP, FRAME_COMMAND] and braked and tau == [0.0] * 7
    lnk.begin(2, 0.0)
    assert lnk.on_frame(*estop(0, 1))[0] == FRAME_ESTOP
    lnk.on_silence(1.0)
    lnk.end(1.0)
    assert not lnk.torque()[1] and lnk.faults() == 0


def test_a_command_beyond_a_torque_limit_is_refused_and_latches():
    lnk = started(tau=[0.0] * 7)
    whats, answered, tau, _ = step(lnk, 1, command(1, [0, 0, 0, 0, 12.5, 0, 0], 1))
    assert whats == [FRAME_COMMAND] and not answered and tau == [0.0] * 7
    assert "TORQUE_LIMIT" in protocol.bit_names(protocol.values(DB, "PlantStatus", "Faults"), lnk.faults())


def test_the_frames_it_sends_decode_with_the_dbc():
    lnk = started()
    q, dq, tau = [0.1 * i for i in range(7)], [0.01 * i for i in range(7)], [1.0 + i for i in range(7)]
    frame_id, data = lnk.state_frame(42, q, dq, tau)
    js = DB.decode_message(frame_id, data, decode_choices=False)
    assert js["Step"] == 42 and protocol.crc_ok(frame_id, data)
    assert all(math.isclose(js[f"Q{i + 1}"], q[i], abs_tol=1e-6) for i in range(7))
    assert all(math.isclose(js[f"TauJ{i + 1}"], tau[i], abs_tol=0.01) for i in range(7))
    assert js["PlantMode"] == 2  # gravity compensated by the arm, not braked, not a lock-step plant
    frame_id, data = lnk.status_frame(42, robot_faults=lnk.robot_error_bit)
    ps = DB.decode_message(frame_id, data, decode_choices=False)
    assert protocol.bit_names(protocol.values(DB, "PlantStatus", "Faults"), ps["Faults"]) == ["ROBOT_ERROR"]
    frame_id, data = lnk.wrench_frame([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    ft = DB.decode_message(frame_id, data)
    assert str(ft["Source"]) == "ROBOT_ESTIMATE" and ft["Fy"] == pytest.approx(-2.0)


def test_bad_parameters_are_refused():
    with pytest.raises(LinkError, match="positive"):
        RobotLink([87.0] * 6, RATE, DT, 3e-3, 6e-4, 1.0)
    with pytest.raises(LinkError, match="positive"):
        RobotLink(TAU_MAX, float("nan"), DT, 3e-3, 6e-4, 1.0)
    assert panda.TAU_RATE_MAX_NM_S == RATE and list(panda.TAU_MAX_NM) == TAU_MAX


def test_with_a_key_the_link_takes_a_command_only_by_its_tag(tmp_path):
    """varimp-franka --auth-key: the link draws the session, tags its frames as varimp_plant does (the tools' Auth
    takes the session from its state), and takes a command only with a valid tag; a bad key file is refused by name."""
    from varimp_tools import frame_auth

    key = tmp_path / "key"
    key.write_bytes(bytes(range(16)))
    key.chmod(0o600)
    lnk = link()
    lnk.authenticate(key)
    ctrl = frame_auth.Auth(frame_auth.load_key(key), db=DB)
    state = lnk.state_frame(0, [0.0] * 7, [0.0] * 7, [0.0] * 7)
    assert ctrl.observe(*state) is None and ctrl.observe(*lnk.tag(state)) == state  # the session is the link's
    assert lnk.begin(0, 0.0) == START
    frame_id, data, fd = command(0, [1.0] + [0] * 6, 0)
    assert lnk.on_frame(frame_id, data, fd) == (0, False)  # held for its tag
    forged = bytearray(ctrl.tag(frame_id, data)[1])
    forged[20] ^= 1
    forged = protocol.seal(0x7F0, forged, forged[2])
    assert lnk.on_frame(0x7F0, forged, True) == (0, False)  # refused: the wait goes on
    assert lnk.on_frame(frame_id, data, fd) == (0, False)
    assert lnk.on_frame(*ctrl.tag(frame_id, data), True) == (FRAME_COMMAND, True)
    assert lnk.end(0.0) and lnk.auth_counts() == (1, 0)
    bad = tmp_path / "open"
    bad.write_bytes(bytes(16))
    bad.chmod(0o644)
    with pytest.raises(LinkError, match="readable or writable by others"):
        link().authenticate(bad)
