"""varimp-franka against a Franka simulator that speaks the robot's own network protocol (franky-sim, MuJoCo,
an FR3 on 127.0.0.1): the unchanged varimp_ctrl binary on one side of the bus, libfranka (pylibfranka) on the
other, both SCHED_FIFO. Hold for 10 s and guided with a varimp-push for 5 s: every cycle answered within its
600 us budget (but for the VM's stalls: at most 0.1 %), the latency state-out to command-in reported; an
EmergencyStop on the bus stops the arm and a release restarts torque control; a killed controller stops it within
the watchdog; a lost robot latches ROBOT_ERROR. make franka-sim-test runs this file alone."""

import contextlib
import json
import os
import pathlib
import signal
import socket
import subprocess
import sys
import time

import can
import pytest

from conftest import BIN, ROOT
from varimp_tools import protocol

pytest.importorskip(
    "pylibfranka", reason="pylibfranka (libfranka's Python bindings) is not installed: make installs it"
)
pytest.importorskip(
    "franky_sim", reason="franky-sim (the Franka protocol simulator) is not installed: make installs it"
)

pytestmark = [pytest.mark.netns_only, pytest.mark.realtime]

VENV = pathlib.Path(sys.executable).parent
GROUP, PORT = "239.74.163.2", 43150
URI = f"udpmc:{GROUP}:{PORT}:0"
# The watchdog of these runs: 20 ms, not varimp-franka's default 3 ms, because this VM stalls a process for 5-50
# ms at times (tests/bus/conftest.py), and a stall of the controller or of the bridge longer than the watchdog
# stops the arm, rightly; each test's summary says how many cycles went unanswered within their budget.
WATCHDOG_MS = 20


class Simulator:
    """franky-sim on 127.0.0.1 (libfranka's command port 1337), started when a test needs it and none runs."""

    def __init__(self):
        self.proc, self.log = None, open(ROOT / "build" / "franky-sim.log", "w")

    def ensure(self):
        if self.proc is not None and self.proc.poll() is None:
            return self
        cmd = [str(VENV / "franky-sim"), "-s", "mujoco", "--hostname", "127.0.0.1"]
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=self.log)
        for _ in range(300):
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", 1337), timeout=0.1):
                time.sleep(1.0)  # listening is not yet serving: a client at once was refused now and then
                return self
            assert self.proc.poll() is None, "franky-sim exited: build/franky-sim.log"
            time.sleep(0.1)
        pytest.fail("franky-sim did not listen on 127.0.0.1:1337 within 30 s")

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(timeout=10)


@pytest.fixture(scope="module")
def simulators():
    sim = Simulator()
    try:
        yield sim
    finally:
        sim.stop()  # by the PID this test started
        sim.log.close()


@pytest.fixture
def simulator(simulators):
    return simulators.ensure()


def controller(config_text, tmp_path, *extra):
    path = tmp_path / "ctrl.toml"
    path.write_text(config_text)
    return subprocess.Popen(
        [str(BIN / "varimp_ctrl"), "--can", URI, "--config", str(path), "--no-lcm", "--rt", "80", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def bridge(duration_s, tmp_path, *extra):
    return subprocess.Popen(
        [
            *(str(VENV / "varimp-franka"), "--robot", "127.0.0.1", "--can", URI, "--realtime", "ignore"),
            *("--duration-s", str(duration_s), "--watchdog-ms", str(WATCHDOG_MS), "--rt", "80"),
            *("--summary", str(tmp_path / "bridge.json"), *extra),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def finish(br, ctrl, tmp_path, timeout_s):
    out, err = br.communicate(timeout=timeout_s)
    if ctrl.poll() is None:
        ctrl.send_signal(signal.SIGTERM)
    ctrl.communicate(timeout=10)
    assert br.returncode == 0, err
    summary = json.loads((tmp_path / "bridge.json").read_text())
    lat, cyc = summary["latency_us"], summary["cycle_us"]
    print(
        f"{summary['cycles']} cycles, {summary['missed']} unanswered within the budget; latency state -> command "
        f"[us]: median {lat['median']:.0f}, p99 {lat['p99']:.0f}, max {lat['max']:.0f}; the bridge's cycle "
        f"(readOnce -> writeOnce) [us]: median {cyc['median']:.0f}, p99 {cyc['p99']:.0f}, max {cyc['max']:.0f}"
    )
    return summary, err


def assert_answered(summary, steps):
    assert summary["cycles"] == steps
    # every cycle answered but for the VM's stalls: 0-4 of 10,000 unanswered in the runs here (tests/bus/conftest.py
    # says what the hypervisor does), never a stretch the watchdog counts
    assert summary["missed"] <= 0.001 * steps, summary
    assert summary["faults"] == [] and summary["braked_cycles"] == 0, summary


def test_hold_for_10_s_every_cycle_answered(simulator, tmp_path):
    ctrl = controller('[controller]\nmode = "hold"\narm = "fr3"\n', tmp_path)
    summary, _ = finish(bridge(10, tmp_path), ctrl, tmp_path, 60)
    assert_answered(summary, 10000)
    assert summary["q_moved_max_rad"] < 0.01  # held at the start pose
    assert 0 < summary["latency_us"]["median"] < 600


def test_hold_on_authenticated_frames(simulator, tmp_path):
    """--auth-key on the bridge and the controller: every cycle answered within the budget as without, every frame
    taken by its tag (the bridge verifies the commands' tags in C, the Python sends its frames' tags)."""
    key = tmp_path / "key"
    key.write_bytes(bytes(range(16)))
    key.chmod(0o600)
    ctrl = controller('[controller]\nmode = "hold"\narm = "fr3"\n', tmp_path, "--auth-key", str(key))
    summary, _ = finish(bridge(5, tmp_path, "--auth-key", str(key)), ctrl, tmp_path, 60)
    assert_answered(summary, 5000)
    assert summary["auth_refused"] == summary["unauth_stops"] == 0, summary
    assert summary["q_moved_max_rad"] < 0.01


def test_guided_with_a_push_for_5_s_moves_the_arm(simulator, tmp_path):
    ctrl = controller('[controller]\nmode = "guided"\narm = "fr3"\n[guided]\nlaw = "off"\n', tmp_path)
    br = bridge(5, tmp_path)
    time.sleep(1.0)
    push = subprocess.run(
        [str(VENV / "varimp-push"), "--can", URI, "constant", "--force", "0", "3", "0", "--duration-s", "2"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert push.returncode == 0, push.stderr
    summary, _ = finish(br, ctrl, tmp_path, 60)
    assert_answered(summary, 5000)
    assert summary["q_moved_max_rad"] > 0.02, summary  # the push moved the arm


def send_estop(active, counter=0):
    db = protocol.load_dbc()
    m = db.get_message_by_name("EmergencyStop")
    data = protocol.encode(db, "EmergencyStop", {"Source": 3, "Reason": 1, "Active": active}, counter)
    with can.Bus(interface="udp_multicast", channel=GROUP, port=PORT, hop_limit=0, fd=True) as bus:
        bus.send(can.Message(arbitration_id=m.frame_id, data=data, is_fd=m.is_fd, is_extended_id=False))


def test_an_emergency_stop_on_the_bus_stops_the_arm(simulator, tmp_path):
    ctrl = controller('[controller]\nmode = "hold"\narm = "fr3"\n', tmp_path)
    br = bridge(3, tmp_path)
    time.sleep(1.5)
    send_estop(1)
    summary, err = finish(br, ctrl, tmp_path, 60)
    assert "ESTOP" in summary["faults"] and summary["braked_cycles"] > 500, summary
    assert "braked: ESTOP" in err and "motion stopped" in err
    assert summary["q_moved_max_rad"] < 0.01  # the arm holds itself


def test_a_release_after_an_emergency_stop_resumes_torque_control(simulator, tmp_path):
    ctrl = controller('[controller]\nmode = "hold"\narm = "fr3"\n', tmp_path)
    br = bridge(4, tmp_path)
    time.sleep(1.5)
    send_estop(1, counter=0)
    time.sleep(1.0)
    send_estop(0, counter=1)  # the explicit reset: the next counter of the same sender
    summary, err = finish(br, ctrl, tmp_path, 60)
    whats = [e["what"] for e in summary["events"]]
    assert len(whats) == 2 and whats[0].startswith("braked: ESTOP") and whats[1].startswith("released"), summary
    stopped, released = (e["step"] for e in summary["events"])
    assert summary["last_answered_step"] > released, summary  # answered again under torque control
    assert summary["braked_cycles"] == released - stopped - 1 and summary["faults"] == [], summary


def test_a_killed_controller_stops_the_arm_within_the_watchdog(simulator, tmp_path):
    ctrl = controller('[controller]\nmode = "hold"\narm = "fr3"\n', tmp_path)
    br = bridge(3, tmp_path)
    time.sleep(1.5)
    os.kill(ctrl.pid, signal.SIGKILL)
    summary, err = finish(br, ctrl, tmp_path, 60)
    assert "WATCHDOG" in summary["faults"], summary
    braked = [e["step"] for e in summary["events"] if e["what"].startswith("braked")]
    assert len(braked) == 1 and braked[0] > 500, summary  # once, after the kill at 1.5 s (the sim: 0.5-0.8 x real time)
    assert braked[0] - summary["last_answered_step"] <= WATCHDOG_MS + 1, summary


def test_a_lost_robot_latches_robot_error_and_the_bridge_exits_1(simulators, tmp_path):
    simulators.stop()  # a fresh simulator: this one is killed
    simulator = simulators.ensure()
    ctrl = controller('[controller]\nmode = "hold"\narm = "fr3"\n', tmp_path)
    br = bridge(8, tmp_path)
    time.sleep(3.0)
    simulator.proc.kill()  # the arm's network goes away (a test after this one starts another simulator)
    out, err = br.communicate(timeout=60)
    ctrl.send_signal(signal.SIGTERM)
    ctrl.communicate(timeout=10)
    assert br.returncode == 1 and "the robot was lost" in err, err
    summary = json.loads((tmp_path / "bridge.json").read_text())
    assert "ROBOT_ERROR" in summary["faults"] and summary["cycles"] > 500, summary
    assert any(e["what"].startswith(("robot error", "robot lost")) for e in summary["events"]), summary
