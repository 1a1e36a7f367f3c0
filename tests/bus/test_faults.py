"""Faults the controller survives, injected on the bus (udp_multicast in the test's network namespace) by a
python-can stand-in for the plant that sends JointState frames in real time at about 1 kHz and reads the
controller's TorqueCommand and CtrlStatus frames (decoded with cantools, checked with the independent CRC).

The controller runs its diagnostic damping mode with a 2 Nm offset on joint 1, so a healthy command is
tau_1 = 2 Nm at rest and the safe command after a latched fault is 0 Nm, reached within the 1000 Nm/s rate
limit (1 Nm per 1 ms step). Each test checks the reaction, the fault bit on CAN and its timing."""

import contextlib
import gc
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from conftest import BIN, GROUP, PORT, URIS
from varimp_tools import panda, protocol

DB = protocol.load_dbc()
JS, TC, CS, PS = (DB.get_message_by_name(n) for n in ("JointState", "TorqueCommand", "CtrlStatus", "PlantStatus"))
Q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
FAULT = protocol.values(DB, "CtrlStatus", "Faults")  # the DBC's value tables, as the firmware's enums
STATE_STALE, STATE_INVALID, STATE_IMPLAUSIBLE = FAULT["STATE_STALE"], FAULT["STATE_INVALID"], FAULT["STATE_IMPLAUSIBLE"]
DEADLINE, PLANT_BRAKED = FAULT["DEADLINE"], FAULT["PLANT_BRAKED"]
WRENCH_BOUND = protocol.values(DB, "CtrlStatus", "Status")["WRENCH_BOUND"]
LIMIT = protocol.values(DB, "CtrlStatus", "BadLimit")
PLANT_FAULT = protocol.values(DB, "PlantStatus", "Faults")
# the stand-in plant runs on the wall clock: real time (conftest.py: its reruns)
pytestmark = [pytest.mark.netns_only, pytest.mark.realtime]
HERE = Path(__file__).parent
SO_RCVBUFFORCE = 33  # <asm-generic/socket.h>; Python's socket module does not name it (root may exceed rmem_max)


class StandIn:
    """The plant's side of the bus: sealed JointState frames out, the controller's frames in."""

    def __init__(self, bus):
        self.bus, self.counter, self.step = bus, 0, 0
        self.commands = {}  # state step -> (t, tau_1)
        self.last_taus = [0.0] * 7  # the controller's previous command [Nm] (it starts from zero)
        self.status = []  # (t, faults)
        self.bad_state = []  # (t, BadJoint, BadLimit) of each CtrlStatus
        self.last_status_frame = None
        self.state_bits = []  # (t, Status): the per-step status bits
        self.sent_s = []  # when each valid state went out
        self.step_us, self.overruns = [], 0  # the controller's own step time [us] and deadline misses

    def state(self, corrupt=None):
        """One state; corrupt: crc | repeat | reorder (the frame is broken), clipped | speeding (a valid frame
        the arm cannot be in: joint 4 at the DBC's lower end, as a plant clips a NaN or an out-of-range value,
        or joint 2 at 10 rad/s, beyond twice its 2.175 rad/s), braked (PlantMode bit 0: the plant's brake)."""
        signals = {**{f"Q{i + 1}": q for i, q in enumerate(Q0)}, "Step": self.step}
        signals.update(
            {"clipped": {"Q4": -8.388608}, "speeding": {"Qd2": 10.0}, "braked": {"PlantMode": 1}}.get(corrupt, {})
        )
        data = protocol.encode(DB, "JointState", signals, self.counter % 256)
        valid_frame = corrupt in (None, "clipped", "speeding", "braked")
        if corrupt == "crc":
            data = bytes([data[0] ^ 0xFF]) + data[1:]
        elif corrupt == "repeat":
            data = protocol.encode(DB, "JointState", {"Step": self.step}, (self.counter - 1) % 256)
        elif corrupt == "reorder":
            data = protocol.encode(DB, "JointState", {"Step": self.step}, (self.counter - 5) % 256)
        self.bus.send(
            can.Message(arbitration_id=JS.frame_id, data=data, is_fd=True, bitrate_switch=True, is_extended_id=False)
        )
        if valid_frame:
            self.counter += 1
        if corrupt is None:
            self.sent_s.append(time.monotonic())
        self.step += 1
        return self.step - 1

    def drain(self, until_s):
        while True:
            left = until_s - time.monotonic()
            m = self.bus.recv(timeout=max(left, 0.0))
            if m is None:
                return
            t = time.monotonic()
            if m.arbitration_id in (TC.frame_id, CS.frame_id) and not protocol.crc_ok(m.arbitration_id, m.data):
                raise AssertionError(f"frame 0x{m.arbitration_id:x} from the controller with a bad CRC")
            if m.arbitration_id == TC.frame_id:
                v = TC.decode(m.data, decode_choices=False)
                taus = [v[f"Tau{i + 1}"] for i in range(7)]
                assert all(abs(x) <= panda.TAU_MAX_NM[i] for i, x in enumerate(taus)), taus
                # and within the rate limit: 1000 Nm/s, 1 Nm per controller step (+ the DBC's 1e-4 Nm steps)
                assert all(abs(x - y) <= 1.0 + 2e-4 for x, y in zip(taus, self.last_taus)), (self.last_taus, taus)
                self.last_taus = taus
                self.commands[int(v["StateStep"])] = (t, taus[0])
            elif m.arbitration_id == CS.frame_id:
                v = CS.decode(m.data, decode_choices=False)
                self.last_status_frame = bytes(m.data)
                self.status.append((t, int(v["Faults"])))
                self.bad_state.append((t, int(v["BadJoint"]), int(v["BadLimit"])))
                self.state_bits.append((t, int(v["Status"])))
                self.step_us.append((t, float(v["StepTime"])))
                self.overruns = int(v["Overruns"])
            if left <= 0:
                return

    def drain_until_quiet(self, quiet_s):
        """Everything still queued, until nothing has come for quiet_s."""
        n = -1
        while n != len(self.commands) + len(self.status):
            n = len(self.commands) + len(self.status)
            self.drain(time.monotonic() + quiet_s)

    def run(self, n, corrupt=None, period_s=1e-3):
        """n states about period_s apart; returns their steps and the time of the last."""
        steps = []
        for _ in range(n):
            steps.append(self.state(corrupt))
            self.drain(time.monotonic() + period_s)
        return steps, time.monotonic()


@contextlib.contextmanager
def controller(*args):
    uri = URIS["udpmc"]
    p = subprocess.Popen(
        [str(BIN / "varimp_ctrl"), "--can", uri, "--no-lcm", *args, "--idle-exit-s", "3"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(0.3)
    bus = can.Bus(interface="udp_multicast", channel=GROUP, port=PORT, fd=True, receive_own_messages=False)
    for name in ("JointState", "FtWrench"):  # cantools builds its codecs on first use: not while states run
        protocol.encode(DB, name, {}, 0)
    gc.collect()
    gc.disable()  # a collection pauses this stand-in ~27 ms, longer than stale_ms: the controller would rightly latch
    try:
        yield StandIn(bus)
    finally:
        gc.enable()
        bus.shutdown()
        try:
            p.communicate(timeout=10)
        finally:
            if p.poll() is None:
                p.kill()


def damping_config(tmp_path, extra=""):
    """The damping controller of these tests (tau_1 = 2 Nm at rest) with stale_ms = 200 instead of the default
    20: this Python stand-in on a 2-core VM pauses for more than 20 ms at times, and the controller then rightly
    latches STATE_STALE, which is not what most of these tests look at. The staleness tests keep the default."""
    cfg = tmp_path / "damping.toml"
    cfg.write_text(
        '[controller]\nmode = "damping"\nstale_ms = 200.0\n'
        + extra
        + "[damping]\ndamping_Nms_rad = 5.0\noffset_Nm = [2.0, 0, 0, 0, 0, 0, 0]\n"
    )
    return cfg


@pytest.fixture
def ctrl(tmp_path):
    with controller("--config", str(damping_config(tmp_path))) as c:
        yield c


@pytest.fixture
def ctrl_default_stale():
    with controller("--damping", "5", "--offset", "1:2.0") as c:
        yield c


def first_fault(status, bit, after_s):
    return next((t for t, fb in status if fb & bit and t >= after_s), None)


def assert_ramps_to_zero(plant, steps):
    taus = [plant.commands[s][1] for s in steps if s in plant.commands]
    assert len(taus) >= 0.9 * len(steps), f"only {len(taus)} of {len(steps)} states answered"
    prev = 2.0
    for x in taus:
        assert abs(x - prev) <= 1.0 + 1e-3 and x <= prev + 1e-4, taus[:10]  # the rate limit, never back up
        prev = x
    assert abs(taus[-1]) < 1e-4 and all(abs(x) < 1e-4 for x in taus[5:]), taus[:10]
    print("safe command ramp, tau_1 [Nm]:", [round(x, 4) for x in taus[:5]])


def test_cantools_decode_prints_the_controllers_mode_state_and_faults_by_name(ctrl):
    """The DBC's value tables: a CtrlStatus frame of the running controller (diagnostic mode damping), as a
    candump log line, decodes with `cantools decode` to Mode DAMPING, State NONE, Faults NONE; after a
    stale latch, Faults STATE_STALE."""

    def decoded():
        line = f"(0.000000) vcan0 {CS.frame_id:03X}##1{ctrl.last_status_frame.hex().upper()}\n"
        r = subprocess.run(
            [sys.executable, "-m", "cantools", "decode", str(protocol.DBC_PATH)],
            input=line,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert r.returncode == 0, r.stderr
        return r.stdout

    ctrl.run(50)
    out = decoded()
    print(out)
    assert "CtrlStatus(" in out and "Mode: DAMPING" in out and "State: NONE" in out and "Faults: NONE" in out
    ctrl.drain(time.monotonic() + 0.3)  # silent plant: stale after stale_ms (200 ms here)
    assert "Faults: STATE_STALE" in decoded()


def test_a_repeated_state_in_lockstep_gets_the_same_command_and_steps_nothing():
    """The plant repeats its first state until a controller answers: in lock-step the controller answers a
    repeat with the same command and does not step its mode again (here the output chain's rate limit,
    1 Nm per step towards the 2 Nm offset, shows any extra step)."""
    with controller("--lockstep", "--damping", "5", "--offset", "1:2.0") as plant:
        got = []

        def answer():
            end = time.monotonic() + 2.0
            while time.monotonic() < end:
                m = plant.bus.recv(timeout=0.5)
                if m is not None and m.arbitration_id == TC.frame_id:
                    v = TC.decode(m.data, decode_choices=False)
                    got.append((int(v["StateStep"]), round(v["Tau1"], 4)))
                    return
            raise AssertionError("no answer")

        for step in (0, 0, 0, 1, 2):
            plant.step = step
            plant.state()
            answer()
    assert got == [(0, 1.0), (0, 1.0), (0, 1.0), (1, 2.0), (2, 2.0)], got


def test_plant_death_latches_stale_reports_it_and_commands_the_safe_torque(ctrl_default_stale):
    ctrl = ctrl_default_stale
    healthy, t_last = ctrl.run(300)
    answered = [ctrl.commands[s][1] for s in healthy if s in ctrl.commands]
    assert len(answered) >= 290 and all(abs(x - 2.0) < 1e-3 for x in answered[10:])
    assert not any(fb & STATE_STALE for _, fb in ctrl.status)
    ctrl.drain(t_last + 0.2)  # the plant is silent for 200 ms
    t_fault = first_fault(ctrl.status, STATE_STALE, t_last)
    assert t_fault is not None, ctrl.status[-5:]
    # stale_ms (20) + the 5 ms receive slice + the 10 ms heartbeat, with 25 ms for this 2-core VM
    print(f"stale: fault on CAN {1e3 * (t_fault - t_last):.1f} ms after the last state")
    assert t_fault - t_last < 0.060, t_fault - t_last
    beats = [t for t, _ in ctrl.status if t > t_last]
    assert len(beats) >= 10, len(beats)  # the heartbeat goes on while the plant is silent
    resumed, _ = ctrl.run(100)
    assert_ramps_to_zero(ctrl, resumed)
    assert all(fb & STATE_STALE for t, fb in ctrl.status if t > t_fault)  # latched


def test_corrupted_states_go_unanswered_then_a_run_latches_invalid(ctrl):
    """Corrupted-CRC, repeated and reordered states are refused: a single one goes unanswered without
    latching (a missed cycle), 20 in a row latch STATE_INVALID (on the 20th exactly: tests/c/test_supervisor.c)
    and the safe ramp."""
    ctrl.run(200)
    refused = [ctrl.run(1, corrupt=c)[0][0] for c in ("crc", "repeat", "reorder")]
    after, _ = ctrl.run(100)
    assert not any(s in ctrl.commands for s in refused)  # refused: never answered
    assert all(
        abs(ctrl.commands[s][1] - 2.0) < 1e-3 for s in after[5:] if s in ctrl.commands
    )  # single misses do not latch
    assert not any(fb & STATE_INVALID for _, fb in ctrl.status)
    bad, t_bad = ctrl.run(25, corrupt="crc")
    assert not any(s in ctrl.commands for s in bad)
    resumed, _ = ctrl.run(100)
    t_fault = first_fault(ctrl.status, STATE_INVALID, t_bad - 0.025)
    assert t_fault is not None and t_fault - t_bad < 0.05, ctrl.status[-5:]
    print(f"corrupted: fault on CAN {1e3 * (t_fault - t_bad):+.1f} ms from the last refused state")
    assert_ramps_to_zero(ctrl, resumed)


@pytest.mark.parametrize(
    "corrupt, joint, limit", [("clipped", 4, "POSITION_LOW"), ("speeding", 2, "SPEED")], ids=["clipped", "speeding"]
)
def test_a_state_the_arm_cannot_be_in_is_answered_safe_and_reported_at_once(ctrl, corrupt, joint, limit):
    """A CRC-valid state the arm cannot be in (joint 4 at the DBC's lower end, as a plant clips a NaN or a value
    beyond the range; joint 2 at 10 rad/s, beyond twice its rated speed) is answered, with the safe command
    (the ramp from 2 Nm at the rate limit), and reported at once: CtrlStatus with STATE_IMPLAUSIBLE, the joint
    and the limit goes out right after that answer, not with the next 10 ms heartbeat."""
    ctrl.run(200)
    t_bad = time.monotonic()
    (bad,), _ = ctrl.run(1, corrupt=corrupt)
    resumed, _ = ctrl.run(100)
    assert bad in ctrl.commands
    t_fault = first_fault(ctrl.status, STATE_IMPLAUSIBLE, t_bad)
    assert t_fault is not None, ctrl.status[-5:]
    print(f"{corrupt}: STATE_IMPLAUSIBLE on CAN {1e3 * (t_fault - t_bad):.1f} ms after the state")
    assert t_fault - ctrl.commands[bad][0] < 0.002 and t_fault - t_bad < 0.01  # with the answer, not 10 ms later
    assert not any(fb & STATE_IMPLAUSIBLE for t, fb in ctrl.status if t < t_bad)
    assert {(j, lim) for t, j, lim in ctrl.bad_state if t >= t_fault} == {(joint, LIMIT[limit])}
    assert_ramps_to_zero(ctrl, [bad] + resumed)


def test_a_braked_plant_stops_the_controller(ctrl):
    """The plant reports its brake (JointState.PlantMode bit 0: its watchdog lost the commands, or an E-stop):
    the controller latches PLANT_BRAKED from that state on, reports it on CAN with the next heartbeat (10 ms)
    and ramps its command to zero; the states after it stay answered."""
    ctrl.run(200)
    t_brake = time.monotonic()
    braked, _ = ctrl.run(100, corrupt="braked")
    t_fault = first_fault(ctrl.status, PLANT_BRAKED, t_brake)
    assert t_fault is not None and t_fault - t_brake < 0.03, ctrl.status[-5:]
    print(f"braked: fault on CAN {1e3 * (t_fault - t_brake):.1f} ms after the first braked state")
    assert not any(fb & PLANT_BRAKED for t, fb in ctrl.status if t < t_brake)
    assert_ramps_to_zero(ctrl, braked)
    healthy, _ = ctrl.run(50)  # brake released: latched all the same
    assert all(abs(ctrl.commands[s][1]) < 1e-4 for s in healthy if s in ctrl.commands)


def test_flood_of_random_frames_keeps_the_controller_answering_within_its_deadline(ctrl):
    # the stand-in hears the flood too: a queue deep enough for all of it, so a frame it misses is not counted
    # against the controller (python-can keeps its one socket private; its default queue drops half of them here)
    ctrl.bus._multicast._socket.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, 256 << 20)
    ctrl.run(100)
    flood = subprocess.Popen(
        [
            sys.executable,
            str(HERE / "flood.py"),
            GROUP,
            str(PORT),
            "10000",
            "5",
            "7",
            str(TC.frame_id),
            str(CS.frame_id),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    steps, t0 = [], time.monotonic()
    while flood.poll() is None:  # a state about every 1 ms while the flood lasts
        steps.append(ctrl.state())
        ctrl.drain(time.monotonic() + 1e-3)
    wall = time.monotonic() - t0
    ctrl.drain_until_quiet(0.2)
    report = json.loads(flood.stdout.read())
    rate = report["sent"] / report["wall_s"]
    steps = steps[:-1]  # the last state went out as the flood ended: its answer may still be on its way
    answered = [s for s in steps if s in ctrl.commands]
    taus = [ctrl.commands[s][1] for s in answered]
    during = [fb for t, fb in ctrl.status if t0 <= t <= t0 + wall]
    print(
        f"flood: {report['sent']} random frames in {report['wall_s']:.2f} s ({rate:.0f}/s), "
        f"{len(answered)} of {len(steps)} states answered"
    )
    # the flood happened: all 50,000 frames, at >= 80 % of 10,000/s on average (the babbler runs at nice 10 beside
    # the controller and the stand-in on 2 cores and catches up after this VM's stalls: 8,720-9,999/s measured)
    assert report["sent"] >= 50000 and rate >= 8000, report
    assert len(answered) == len(steps), sorted(set(steps) - set(answered))[:10]
    gaps = [b - a for a, b in zip(ctrl.sent_s, ctrl.sent_s[1:]) if a >= t0]
    print(f"flood: longest gap between states sent {1e3 * max(gaps):.1f} ms")
    assert max(gaps) < 0.2, "the stand-in stalled beyond stale_ms: the test measures nothing"
    steps_us = [us for t, us in ctrl.step_us if t0 <= t <= t0 + wall]
    print(f"flood: controller step time (CtrlStatus.StepTime) max {max(steps_us):.0f} us, overruns {ctrl.overruns}")
    bad = [(i, x) for i, x in enumerate(taus) if abs(x - 2.0) >= 1e-3]
    assert not bad, (bad[:5], sorted({fb for _, fb in ctrl.status}))  # healthy commands throughout: nothing latched
    assert during and not any(fb & (STATE_INVALID | STATE_STALE) for fb in during), during[-3:]
    # state in to command out within deadline_us (500 us); a late step here is this VM preempting the process
    # (0-5 of ~3500 measured on calm days, 46 of 2967 on 2026-12-22 when 1-ms sleeps woke up to 52 ms late), 20 in
    # a row would latch DEADLINE (asserted above: nothing latched). A controller the flood slowed would be late
    # in most steps.
    assert ctrl.overruns <= 0.05 * len(steps), (ctrl.overruns, len(steps))


def test_human_wrench_beyond_its_bound_is_not_followed_and_flagged(tmp_path):
    """Guided mode (admittance base): a 100 N push (bound 60 N) is not followed and raises WRENCH_BOUND on
    CAN while it lasts; 10 N is followed. The bit is not latched: the force is refused, the arm stays under
    control."""
    cfg = tmp_path / "guided.toml"
    cfg.write_text(
        '[controller]\nmode = "guided"\nstale_ms = 200.0\n[guided]\nwrench_bound_N = 60.0\n'
    )  # as damping_config
    ft = DB.get_message_by_name("FtWrench")
    with controller("--config", str(cfg)) as plant:
        counter = iter(range(10**6))

        def push(fy, n):  # along y: the TCP lies in the x-z plane, so joint 1 feels it
            steps = []
            for _ in range(n):
                data = protocol.encode(DB, "FtWrench", {"Source": 1, "Fy": fy}, next(counter) % 256)
                plant.bus.send(
                    can.Message(
                        arbitration_id=ft.frame_id, data=data, is_fd=True, bitrate_switch=True, is_extended_id=False
                    )
                )
                steps.append(plant.state())
                plant.drain(time.monotonic() + 1e-3)
            return steps

        rest = push(0.0, 200)
        t_big = time.monotonic()
        big = push(100.0, 200)
        t_small = time.monotonic()
        small = push(10.0, 200)
        plant.drain(time.monotonic() + 0.05)
    tau = lambda steps: [plant.commands[s][1] for s in steps if s in plant.commands]  # noqa: E731
    flagged = [sb & WRENCH_BOUND for t, sb in plant.state_bits if t_big + 0.02 < t < t_small]
    assert flagged and all(flagged), flagged
    assert not any(sb & WRENCH_BOUND for t, sb in plant.state_bits if t > t_small + 0.03)
    # the arm does not move under the refused push (no admittance reference): the command stays the rest one
    assert max(abs(x - tau(rest)[-1]) for x in tau(big)) < 1e-3
    assert max(abs(x - tau(rest)[-1]) for x in tau(small)) > 0.05  # 10 N is followed: the reference moves


def malformed(data, k):
    """The k-th of four broken TorqueCommand frames (all four answer each state): bad CRC, an FD length the DBC does
    not have, a classic
    frame, a repeated counter (sealed with the previous frame's counter)."""
    kind = k % 4
    if kind == 0:
        return can.Message(
            arbitration_id=TC.frame_id, data=bytes([data[0] ^ 0x5A]) + data[1:], is_fd=True, is_extended_id=False
        )
    if kind == 1:
        return can.Message(arbitration_id=TC.frame_id, data=data[:24], is_fd=True, is_extended_id=False)
    if kind == 2:
        return can.Message(arbitration_id=TC.frame_id, data=data[:8], is_fd=False, is_extended_id=False)
    return can.Message(
        arbitration_id=TC.frame_id,
        data=protocol.seal(TC.frame_id, data, (data[2] - 1) % 256),
        is_fd=True,
        is_extended_id=False,
    )


class LockstepPlant:
    """The real plant in lock-step on the test's bus (ground truth logged), with this test as its controller:
    frames() yields every CRC-valid JointState and PlantStatus it sends, decoded, until it ends."""

    def __init__(self, tmp_path, duration_s):
        self.gt_log = tmp_path / "gt.lcmlog"
        self.proc = subprocess.Popen(
            [
                str(BIN / "varimp_plant"),
                "--can",
                URIS["udpmc"],
                "--lockstep",
                "--duration-s",
                str(duration_s),
                "--lcm",
                f"file://{self.gt_log}?mode=w",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.bus = can.Bus(interface="udp_multicast", channel=GROUP, port=PORT, fd=True)
        self.tc_counter = 0
        for name in ("TorqueCommand", "EmergencyStop"):  # cantools builds its codecs on first use: not mid-run
            protocol.encode(DB, name, {}, 0)
        # a collection pauses this stand-in ~27 ms: braked, the plant waits 1 ms per state, so those states
        # would go unanswered and the test would measure the garbage collector (as the controller() helper)
        gc.collect()
        gc.disable()

    def frames(self):
        deadline = time.monotonic() + 60
        while self.proc.poll() is None and time.monotonic() < deadline:
            m = self.bus.recv(timeout=0.5)
            if m is None or not protocol.crc_ok(m.arbitration_id, m.data):
                continue
            if m.arbitration_id in (JS.frame_id, PS.frame_id):
                msg = JS if m.arbitration_id == JS.frame_id else PS
                yield msg.name, msg.decode(m.data, decode_choices=False)

    def command(self, step, tau5):
        """The TorqueCommand answering state `step`: tau5 on joint 5; returns its sealed payload."""
        data = protocol.encode(
            DB, "TorqueCommand", {"CmdMode": 1, "Tau5": tau5, "StateStep": step}, self.tc_counter % 256
        )
        self.tc_counter += 1
        return data

    def finish(self):
        """The plant's JSON summary and its ground truth, once it has ended."""
        gc.enable()
        try:
            self.bus.shutdown()
            out, err = self.proc.communicate(timeout=30)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        assert self.proc.returncode == 0, err
        import lcm

        from varimp import ground_truth_t

        return json.loads(out.splitlines()[-1]), [
            ground_truth_t.decode(e.data) for e in lcm.EventLog(str(self.gt_log), "r")
        ]


def fd(frame_id, data):
    return can.Message(arbitration_id=frame_id, data=data, is_fd=True, bitrate_switch=True, is_extended_id=False)


@pytest.mark.parametrize(
    "bad_tau5, bit, broken",
    [(100.0, PLANT_FAULT["TORQUE_LIMIT"], False), (5.0, PLANT_FAULT["TORQUE_RATE"], False), (5.0, 0, True)],
    ids=["limit", "rate", "malformed"],
)
def test_plant_refuses_torques_beyond_the_limits_and_brakes(tmp_path, bad_tau5, bit, broken):
    """Faults the plant survives: a (python-can) controller answers 200 lock-step states validly (0.5 Nm on
    joint 5), then asks 100 Nm (limit 12 Nm: TORQUE_LIMIT) or jumps to 5 Nm (4.5 Nm in 1 ms, rate limit
    1000 Nm/s: TORQUE_RATE), or sends only malformed frames (bad CRC, wrong length, classic, repeated counter)
    asking 5 Nm. The plant never applies it (ground truth: every applied command as sent before), latches the
    bit on CAN (PlantStatus.Faults; malformed frames are dropped and counted, no bit but the watchdog's) and
    brakes by its watchdog 3 steps later."""
    plant = LockstepPlant(tmp_path, 0.5)
    status, first_bad, answered = [], None, 0
    for name, v in plant.frames():
        if name == "PlantStatus":
            status.append(int(v["Faults"]))
            continue
        step = int(v["Step"])
        tau5 = 0.5 if answered < 200 else bad_tau5
        if tau5 != 0.5 and first_bad is None:
            first_bad = step
        if broken and tau5 != 0.5:  # broken frames do not advance the counter: the repeated one repeats the last
            data = protocol.encode(
                DB, "TorqueCommand", {"CmdMode": 1, "Tau5": tau5, "StateStep": step}, plant.tc_counter % 256
            )
            for k in range(4):
                plant.bus.send(malformed(data, k))
        else:
            plant.bus.send(fd(TC.frame_id, plant.command(step, tau5)))
        answered += 1
    p, gt = plant.finish()
    applied = [g.tau_cmd_Nm for g in gt]
    print(p)
    assert first_bad is not None
    if broken:
        assert p["refused_commands"] == 0 and p["rx_rejected"] >= 12 and p["faults"] == 1  # dropped; the watchdog's bit
    else:
        assert p["refused_commands"] >= 1 and p["faults"] & bit and p["faults"] & 1  # latched: limit or rate, watchdog
        assert any(fb & bit for fb in status)  # reported on CAN
    assert 0 < p["brake_step"] - first_bad <= 4  # watchdog_ms = 3 steps of simulated time
    assert max(abs(t[4]) for t in applied) <= 0.5 + 1e-9  # the refused command never applied
    assert any(fb & 1 for fb in status)  # the brake reported on CAN


def test_a_run_of_missed_deadlines_latches_the_fault_and_the_safe_command(tmp_path):
    """A controller too slow for its deadline: with deadline_us at its 1 us minimum every real step (state in
    to command out, one CAN send included: 8-63 us here) is late; 20 late steps in a row latch DEADLINE (on CAN)
    and the command ramps to zero. The same controller at the default 500 us latches nothing (the healthy runs
    above)."""
    cfg = damping_config(tmp_path, "deadline_us = 1.0\n")
    with controller("--config", str(cfg)) as plant:
        steps, _ = plant.run(200)
        plant.drain(time.monotonic() + 0.05)
    print("deadline: overruns", plant.overruns, "step times [us]", sorted({round(us) for _, us in plant.step_us})[:8])
    assert any(fb & DEADLINE for _, fb in plant.status), plant.status[-3:]
    assert plant.overruns >= 20
    taus = [plant.commands[s][1] for s in steps if s in plant.commands]
    assert abs(taus[-1]) < 1e-4 and min(taus) >= -1e-4  # the safe command, reached within the rate limit
    assert all(abs(b - a) <= 1.0 + 1e-3 for a, b in zip(taus, taus[1:]))


@pytest.mark.parametrize("how", ["dies", "stalls"])
def test_plant_brakes_when_the_controller_dies_or_stalls(tmp_path, how):
    """Faults the plant survives, in real time: the controller (damping mode) runs 1 s with the real plant, then
    is killed (SIGKILL) or stopped (SIGSTOP, continued 300 ms later). The plant brakes when its watchdog runs
    out, 100 ms here (measured on the one clock both share: ground truth utime_us is CLOCK_MONOTONIC in real
    time; with the default 3 ms this 2-core VM's scheduling alone sometimes leaves a 3 ms gap in a healthy run,
    as the lock-step tests' watchdog measures in simulated time, and with 20 ms a stall of 20-52 ms braked
    2 of 6 runs on 2026-12-22 before the signal). A stalled
    controller that comes back finds the plant braked and latches PLANT_BRAKED (and STATE_STALE: 300 ms
    without a state), so it commands the safe ramp instead of resuming."""
    import lcm

    from varimp import ground_truth_t

    gt_log = tmp_path / "gt.lcmlog"
    plant = subprocess.Popen(
        [
            str(BIN / "varimp_plant"),
            "--can",
            URIS["udpmc"],
            "--duration-s",
            "2.5",
            "--watchdog-ms",
            "100",
            "--lcm",
            f"file://{gt_log}?mode=w",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    ctrl = subprocess.Popen(
        [str(BIN / "varimp_ctrl"), "--can", URIS["udpmc"], "--no-lcm", "--damping", "5", "--idle-exit-s", "0.5"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        time.sleep(1.0)
        t_signal = time.monotonic()
        os.kill(ctrl.pid, signal.SIGKILL if how == "dies" else signal.SIGSTOP)
        if how == "stalls":
            time.sleep(0.3)
            os.kill(ctrl.pid, signal.SIGCONT)
        p_out, p_err = plant.communicate(timeout=30)
        c_out, c_err = ctrl.communicate(timeout=30)
    finally:
        for p in (plant, ctrl):
            if p.poll() is None:
                p.kill()
                p.wait()
    assert plant.returncode == 0, p_err
    gt = [ground_truth_t.decode(e.data) for e in lcm.EventLog(str(gt_log), "r")]
    braked = [m for m in gt if m.plant_state == 2]
    assert braked, "the plant never braked"
    early = [m.step for m in gt if m.plant_state == 2 and m.utime_us * 1e-6 < t_signal]
    assert not early, (early[:3], json.loads(p_out))
    latency = braked[0].utime_us * 1e-6 - t_signal
    print(f"controller {how}: plant braked {1e3 * latency:.1f} ms after the signal (watchdog 100 ms)")
    p = json.loads(p_out)
    # exactly the watchdog's 100 steps after the last command it got; in wall time less when the real-time clock
    # catches up after a stall of this VM (it steps the missed ticks back to back), more by scheduling slack
    if how == "dies":  # (a stalled controller that resumes commands again after the brake)
        assert p["brake_step"] - p["last_command_step"] == 100, p
    assert 0.075 < latency < 0.125, latency  # 25 ms either side: a stall of either program (90.0-109.4 ms measured)
    assert p["faults"] & PLANT_FAULT["WATCHDOG"]
    if how == "stalls":
        assert ctrl.returncode == 0, c_err
        faults = json.loads(c_out)["faults"]
        assert faults & PLANT_BRAKED and faults & STATE_STALE, faults


def test_estop_then_release_then_normal_control_in_lockstep(tmp_path):
    """The plant in lock-step with a (python-can) controller answering every state with 0.5 Nm on joint 5:
    EmergencyStop Active = 1 after 200 answers brakes it at once (ESTOP on CAN, nothing applied), and braked it
    still waits up to one 1 ms step for each answer (a braked plant that ran ahead would leave most states
    unanswered); Active = 0 after 400 answers is the reset
    (every latched bit cleared, plant_guard.h) and control resumes: the commands are applied again, the
    watchdog does not brake, and the plant ends running with no fault."""
    plant = LockstepPlant(tmp_path, 0.8)
    es_msg = DB.get_message_by_name("EmergencyStop")
    status, braked_gaps, last_js = [], [], None
    stop_step = release_step = None
    answered = 0
    for name, v in plant.frames():
        if name == "PlantStatus":
            status.append(v)
            continue
        now = time.monotonic()
        if int(v["PlantMode"]) & 1 and last_js is not None:
            braked_gaps.append(now - last_js)
        last_js = now
        step = int(v["Step"])
        if answered in (200, 400):
            active = 1 if answered == 200 else 0
            stop_step, release_step = (step, release_step) if active else (stop_step, step)
            es = protocol.encode(DB, "EmergencyStop", {"Source": 3, "Reason": 1, "Active": active}, answered // 200)
            plant.bus.send(can.Message(arbitration_id=es_msg.frame_id, data=es, is_fd=False, is_extended_id=False))
        plant.bus.send(fd(TC.frame_id, plant.command(step, 0.5)))
        answered += 1
    p, gt = plant.finish()
    print(
        p, f"braked: {len(braked_gaps)} states, mean period {1e3 * sum(braked_gaps) / max(1, len(braked_gaps)):.2f} ms"
    )
    assert p["steps"] == 800 and p["resets"] == 1 and p["faults"] == 0
    assert stop_step <= p["brake_step"] <= stop_step + 1
    assert any(int(s["Faults"]) & PLANT_FAULT["ESTOP"] and int(s["State"]) == 2 for s in status)
    assert int(status[-1]["Faults"]) == 0 and int(status[-1]["State"]) == 1
    # running, every state was answered (lock-step waits for it); braked, the plant waits for each answer up
    # to one 1 ms step instead of running ahead: a state goes unanswered only while braked, and then only when
    # this stand-in took longer than that (a loaded machine). A plant that ran ahead (a step is ~20 us) would
    # leave braked states unanswered at a period far below the stand-in's answer: so either every state was
    # answered (each braked one at the stand-in's pace, 0.15-0.2 ms on a fast day) or the braked states kept a
    # period of at least 0.3 ms (waits of up to 1 ms for the answers that came late)
    braked_states = sum(1 for g in gt if g.plant_state == 2)  # from the ground truth: how long it really braked
    assert 0 < braked_states and p["steps"] - braked_states <= p["commands"] <= p["steps"], (p, braked_states)
    mean_braked_period_s = sum(braked_gaps) / max(1, len(braked_gaps))
    assert braked_gaps and (p["commands"] == p["steps"] or mean_braked_period_s >= 0.3e-3), (p, mean_braked_period_s)
    by_step = {g.step: g for g in gt}
    braked = [g for g in gt if p["brake_step"] < g.step < release_step]
    after = [g for g in gt if g.step > release_step + 2]
    assert braked and all(g.plant_state == 2 and g.tau_cmd_Nm[4] == 0.0 for g in braked)
    assert len(after) > 100 and all(g.plant_state == 1 and abs(g.tau_cmd_Nm[4] - 0.5) < 1e-3 for g in after)
    assert by_step[p["brake_step"] - 1].plant_state == 1
