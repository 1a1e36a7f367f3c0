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
from varimp_tools import protocol

DB = protocol.load_dbc()
JS, TC, CS = (DB.get_message_by_name(n) for n in ("JointState", "TorqueCommand", "CtrlStatus"))
Q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
STATE_STALE, STATE_INVALID, WRENCH_BOUND = 1 << 2, 1 << 3, 1 << 4
DEADLINE, PLANT_BRAKED = 1 << 6, 1 << 7
pytestmark = pytest.mark.netns_only
HERE = Path(__file__).parent
SO_RCVBUFFORCE = 33  # <asm-generic/socket.h>; Python's socket module does not name it (root may exceed rmem_max)


class StandIn:
    """The plant's side of the bus: sealed JointState frames out, the controller's frames in."""

    def __init__(self, bus):
        self.bus, self.counter, self.step = bus, 0, 0
        self.commands = {}   # state step -> (t, tau_1)
        self.last_taus = [0.0] * 7  # the controller's previous command [Nm] (it starts from zero)
        self.status = []     # (t, faults)
        self.sent_s = []     # when each valid state went out
        self.step_us, self.overruns = [], 0  # the controller's own step time [us] and deadline misses

    def state(self, corrupt=None):
        """One state; corrupt: crc | repeat | reorder (the frame is broken), clipped | speeding (a valid frame
        the arm cannot be in: joint 4 at the DBC's lower end, as a plant clips a NaN or an out-of-range value,
        or joint 2 at 10 rad/s, beyond twice its 2.175 rad/s), braked (PlantMode bit 0: the plant's brake)."""
        signals = {**{f"Q{i + 1}": q for i, q in enumerate(Q0)}, "Step": self.step}
        signals.update({"clipped": {"Q4": -8.388608}, "speeding": {"Qd2": 10.0}, "braked": {"PlantMode": 1}}.get(corrupt, {}))
        data = protocol.encode(DB, "JointState", signals, self.counter % 256)
        valid_frame = corrupt in (None, "clipped", "speeding", "braked")
        if corrupt == "crc":
            data = bytes([data[0] ^ 0xFF]) + data[1:]
        elif corrupt == "repeat":
            data = protocol.encode(DB, "JointState", {"Step": self.step}, (self.counter - 1) % 256)
        elif corrupt == "reorder":
            data = protocol.encode(DB, "JointState", {"Step": self.step}, (self.counter - 5) % 256)
        self.bus.send(can.Message(arbitration_id=JS.frame_id, data=data, is_fd=True, bitrate_switch=True,
                                  is_extended_id=False))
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
                v = TC.decode(m.data)
                taus = [v[f"Tau{i + 1}"] for i in range(7)]
                assert all(abs(x) <= (87 if i < 4 else 12) for i, x in enumerate(taus)), taus
                # and within the rate limit: 1000 Nm/s, 1 Nm per controller step (+ the DBC's 1e-4 Nm steps)
                assert all(abs(x - y) <= 1.0 + 2e-4 for x, y in zip(taus, self.last_taus)), (self.last_taus, taus)
                self.last_taus = taus
                self.commands[int(v["StateStep"])] = (t, taus[0])
            elif m.arbitration_id == CS.frame_id:
                v = CS.decode(m.data)
                self.status.append((t, int(v["Faults"])))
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
    p = subprocess.Popen([str(BIN / "varimp_ctrl"), "--can", uri, "--no-lcm", *args, "--idle-exit-s", "3"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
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


@pytest.fixture
def ctrl():
    with controller("--damping", "5", "--offset", "1:2.0") as c:
        yield c


@pytest.fixture
def ctrl_slow_stale(tmp_path):
    """The same controller with stale_ms = 200: the flood test measures throughput, and this stand-in on a
    2-core VM sometimes pauses for more than the default 20 ms (which the controller then rightly reports)."""
    cfg = tmp_path / "flood.toml"
    cfg.write_text('[controller]\nmode = "damping"\nstale_ms = 200.0\n'
                   '[damping]\ndamping_Nms_rad = 5.0\noffset_Nm = [2.0, 0, 0, 0, 0, 0, 0]\n')
    with controller("--config", str(cfg)) as c:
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


def test_plant_death_latches_stale_reports_it_and_commands_the_safe_torque(ctrl):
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


@pytest.mark.parametrize("singles, run_kind", [(("crc", "repeat", "reorder"), "crc"), (("clipped",), "clipped"),
                                               (("speeding",), "speeding")], ids=["corrupted", "clipped", "speeding"])
def test_refused_states_go_unanswered_then_a_run_latches_invalid(ctrl, singles, run_kind):
    """Corrupted-CRC, repeated and reordered states, and CRC-valid ones the arm cannot be in (beyond its joint
    limits: the wire cannot carry NaN, a plant clips it, or a value beyond the signal's range, to the range's
    end; or beyond twice its rated speed), are refused: a single one goes unanswered without latching, 20 in a
    row latch STATE_INVALID and the safe ramp."""
    ctrl.run(200)
    refused = [ctrl.run(1, corrupt=c)[0][0] for c in singles]
    after, _ = ctrl.run(100)
    assert not any(s in ctrl.commands for s in refused)  # refused: never answered
    assert all(abs(ctrl.commands[s][1] - 2.0) < 1e-3 for s in after[5:] if s in ctrl.commands)  # single misses do not latch
    assert not any(fb & STATE_INVALID for _, fb in ctrl.status)
    bad, t_bad = ctrl.run(25, corrupt=run_kind)
    assert not any(s in ctrl.commands for s in bad)
    resumed, _ = ctrl.run(100)
    t_fault = first_fault(ctrl.status, STATE_INVALID, t_bad - 0.025)
    assert t_fault is not None and t_fault - t_bad < 0.05, ctrl.status[-5:]
    print(f"{run_kind}: fault on CAN {1e3 * (t_fault - t_bad):+.1f} ms from the last refused state")
    assert_ramps_to_zero(ctrl, resumed)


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


def test_flood_of_random_frames_keeps_the_controller_answering_within_its_deadline(ctrl_slow_stale):
    ctrl = ctrl_slow_stale
    # the stand-in hears the flood too: a queue deep enough for all of it, so a frame it misses is not counted
    # against the controller (python-can keeps its one socket private; its default queue drops half of them here)
    ctrl.bus._multicast._socket.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, 256 << 20)
    ctrl.run(100)
    flood = subprocess.Popen([sys.executable, str(HERE / "flood.py"), GROUP, str(PORT), "10000", "5", "7",
                              str(TC.frame_id), str(CS.frame_id)], stdout=subprocess.PIPE, text=True)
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
    print(f"flood: {report['sent']} random frames in {report['wall_s']:.2f} s ({rate:.0f}/s), "
          f"{len(answered)} of {len(steps)} states answered")
    assert report["sent"] >= 50000 and report["wall_s"] < 5.1, report  # 10,000 per second for 5 s
    assert len(answered) == len(steps), sorted(set(steps) - set(answered))[:10]
    gaps = [b - a for a, b in zip(ctrl.sent_s, ctrl.sent_s[1:]) if a >= t0]
    print(f"flood: longest gap between states sent {1e3 * max(gaps):.1f} ms")
    assert max(gaps) < 0.2, "the stand-in stalled beyond stale_ms: the test measures nothing"
    steps_us = [us for t, us in ctrl.step_us if t0 <= t <= t0 + wall]
    print(f"flood: controller step time (CtrlStatus.StepTime) max {max(steps_us):.0f} us, overruns {ctrl.overruns}")
    bad = [(i, x) for i, x in enumerate(taus) if abs(x - 2.0) >= 1e-3]
    assert not bad, (bad[:5], sorted({fb for _, fb in ctrl.status}))  # healthy commands throughout: nothing latched
    assert during and not any(fb & (STATE_INVALID | STATE_STALE) for fb in during), during[-3:]
    assert ctrl.overruns <= 0.001 * len(steps)  # state in to command out within deadline_us (500 us)


def test_human_wrench_beyond_its_bound_is_not_followed_and_flagged(tmp_path):
    """Guided mode (admittance base): a 100 N push (bound 60 N) is not followed and raises WRENCH_BOUND on
    CAN while it lasts; 10 N is followed. The bit is not latched: the force is refused, the arm stays under
    control."""
    cfg = tmp_path / "guided.toml"
    cfg.write_text('[controller]\nmode = "guided"\n[guided]\nwrench_bound_N = 60.0\n')
    ft = DB.get_message_by_name("FtWrench")
    with controller("--config", str(cfg)) as plant:
        counter = iter(range(10 ** 6))

        def push(fy, n):  # along y: the TCP lies in the x-z plane, so joint 1 feels it
            steps = []
            for _ in range(n):
                data = protocol.encode(DB, "FtWrench", {"Source": 1, "Fy": fy}, next(counter) % 256)
                plant.bus.send(can.Message(arbitration_id=ft.frame_id, data=data, is_fd=True, bitrate_switch=True,
                                           is_extended_id=False))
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
    flagged = [fb & WRENCH_BOUND for t, fb in plant.status if t_big + 0.02 < t < t_small]
    assert flagged and all(flagged), flagged
    assert not any(fb & WRENCH_BOUND for t, fb in plant.status if t > t_small + 0.03)
    # the arm does not move under the refused push (no admittance reference): the command stays the rest one
    assert max(abs(x - tau(rest)[-1]) for x in tau(big)) < 1e-3
    assert max(abs(x - tau(rest)[-1]) for x in tau(small)) > 0.05  # 10 N is followed: the reference moves


def malformed(data, k):
    """The k-th of four broken TorqueCommand frames (all four answer each state): bad CRC, an FD length the DBC does not have, a classic
    frame, a repeated counter (sealed with the previous frame's counter)."""
    kind = k % 4
    if kind == 0:
        return can.Message(arbitration_id=TC.frame_id, data=bytes([data[0] ^ 0x5A]) + data[1:], is_fd=True, is_extended_id=False)
    if kind == 1:
        return can.Message(arbitration_id=TC.frame_id, data=data[:24], is_fd=True, is_extended_id=False)
    if kind == 2:
        return can.Message(arbitration_id=TC.frame_id, data=data[:8], is_fd=False, is_extended_id=False)
    return can.Message(arbitration_id=TC.frame_id, data=protocol.seal(TC.frame_id, data, (data[2] - 1) % 256),
                       is_fd=True, is_extended_id=False)


@pytest.mark.parametrize("bad_tau5, bit, broken", [(100.0, 1 << 2, False), (5.0, 1 << 3, False), (5.0, 0, True)],
                         ids=["limit", "rate", "malformed"])
def test_plant_refuses_torques_beyond_the_limits_and_brakes(tmp_path, bad_tau5, bit, broken):
    """Faults the plant survives: a (python-can) controller answers 200 lock-step states validly (0.5 Nm on
    joint 5), then asks 100 Nm (limit 12 Nm: TORQUE_LIMIT) or jumps to 5 Nm (4.5 Nm in 1 ms, rate limit
    1000 Nm/s: TORQUE_RATE), or sends only malformed frames (bad CRC, wrong length, classic, repeated counter)
    asking 5 Nm. The plant never applies it (ground truth: every applied command as sent before), latches the
    bit on CAN (PlantStatus.Faults; malformed frames are dropped and counted, no bit but the watchdog's) and
    brakes by its watchdog 3 steps later."""
    gt_log = tmp_path / "gt.lcmlog"
    plant = subprocess.Popen([str(BIN / "varimp_plant"), "--can", URIS["udpmc"], "--lockstep", "--duration-s", "0.5",
                              "--lcm", f"file://{gt_log}?mode=w"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ps = DB.get_message_by_name("PlantStatus")
    status, first_bad = [], None
    try:
        with can.Bus(interface="udp_multicast", channel=GROUP, port=PORT, fd=True) as bus:
            counter, answered = 0, 0
            deadline = time.monotonic() + 60
            while plant.poll() is None and time.monotonic() < deadline:
                m = bus.recv(timeout=0.5)
                if m is None or not protocol.crc_ok(m.arbitration_id, m.data):
                    continue
                if m.arbitration_id == ps.frame_id:
                    status.append(int(ps.decode(m.data)["Faults"]))
                if m.arbitration_id != JS.frame_id:
                    continue
                step = int(JS.decode(m.data)["Step"])
                tau5 = 0.5 if answered < 200 else bad_tau5
                if tau5 != 0.5 and first_bad is None:
                    first_bad = step
                data = protocol.encode(DB, "TorqueCommand", {"CmdMode": 1, "Tau5": tau5, "StateStep": step}, counter % 256)
                msg = can.Message(arbitration_id=TC.frame_id, data=data, is_fd=True, bitrate_switch=True, is_extended_id=False)
                for m in ([malformed(data, k) for k in range(4)] if broken and tau5 != 0.5 else [msg]):
                    bus.send(m)
                # broken frames do not advance the counter: the repeated one repeats the last accepted counter
                counter, answered = counter + (0 if broken and tau5 != 0.5 else 1), answered + 1
        out, err = plant.communicate(timeout=30)
    finally:
        if plant.poll() is None:
            plant.kill()
            plant.wait()
    assert plant.returncode == 0, err
    p = json.loads(out.splitlines()[-1])
    import lcm
    from varimp import ground_truth_t
    applied = [ground_truth_t.decode(e.data).tau_cmd_Nm for e in lcm.EventLog(str(gt_log), "r")]
    print(p)
    assert first_bad is not None
    if broken:
        assert p["refused_commands"] == 0 and p["rx_rejected"] >= 12 and p["faults"] == 1  # dropped; the watchdog's bit
    else:
        assert p["refused_commands"] >= 1 and p["faults"] & bit and p["faults"] & 1  # latched: limit or rate, watchdog
        assert any(fb & bit for fb in status)               # reported on CAN
    assert 0 < p["brake_step"] - first_bad <= 4             # watchdog_ms = 3 steps of simulated time
    assert max(abs(t[4]) for t in applied) <= 0.5 + 1e-9  # the refused command never applied
    assert any(fb & 1 for fb in status)                     # the brake reported on CAN


def test_a_run_of_missed_deadlines_latches_the_fault_and_the_safe_command(tmp_path):
    """A controller too slow for its deadline: with deadline_us at its 1 us minimum every real step (state in to
    command out, one CAN send included: 8-63 us here) is late; 20 late steps in a row latch DEADLINE (on CAN) and the command ramps to
    zero. The same controller at the default 500 us latches nothing (the healthy runs above)."""
    cfg = tmp_path / "slow.toml"
    cfg.write_text('[controller]\nmode = "damping"\ndeadline_us = 1.0\nstale_ms = 200.0\n'
                   '[damping]\ndamping_Nms_rad = 5.0\noffset_Nm = [2.0, 0, 0, 0, 0, 0, 0]\n')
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
    out, 20 ms here (measured on the one clock both share: ground truth utime_us is CLOCK_MONOTONIC in real
    time; with the default 3 ms this 2-core VM's scheduling alone sometimes leaves a 3 ms gap in a healthy run,
    as the lock-step tests' watchdog measures in simulated time). A stalled
    controller that comes back finds the plant braked and latches PLANT_BRAKED (and STATE_STALE: 300 ms
    without a state), so it commands the safe ramp instead of resuming."""
    import lcm
    from varimp import ground_truth_t
    gt_log = tmp_path / "gt.lcmlog"
    plant = subprocess.Popen([str(BIN / "varimp_plant"), "--can", URIS["udpmc"], "--duration-s", "2.5",
                              "--watchdog-ms", "20", "--lcm", f"file://{gt_log}?mode=w"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ctrl = subprocess.Popen([str(BIN / "varimp_ctrl"), "--can", URIS["udpmc"], "--no-lcm", "--damping", "5",
                             "--idle-exit-s", "0.5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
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
    print(f"controller {how}: plant braked {1e3 * latency:.1f} ms after the signal (watchdog 20 ms)")
    assert 0.019 < latency < 0.035, latency  # not before the watchdog ran out; then within a step + scheduling
    assert json.loads(p_out)["faults"] & 1  # the watchdog's bit
    if how == "stalls":
        assert ctrl.returncode == 0, c_err
        faults = json.loads(c_out)["faults"]
        assert faults & PLANT_BRAKED and faults & STATE_STALE, faults
