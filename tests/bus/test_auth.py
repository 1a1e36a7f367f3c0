"""Authenticated frames against a rogue node (issue 29): a python-can node that knows the DBC, the CRC and the
counters but not the key. It cannot move the arm (the same node without authentication does), it can stop it
(stopping must stay possible) but not release it, and a recording of authenticated frames replayed later is
refused, from another run or from the same one. udp_multicast inside the test's network namespace; the plant's
ground truth goes to an LCM log file."""

import os
import pathlib
import subprocess
import tempfile
import threading
import time

import can
import numpy as np
import pytest

from conftest import BIN, GROUP, ROOT
from varimp_tools import frame_auth, protocol, run_summary

DB = protocol.load_dbc()
MSG = {m.name: m for m in DB.messages}
SCENES = ROOT / "sim_plant" / "scenes"
PORT = 43171  # a port of these tests' own
URI = f"udpmc:{GROUP}:{PORT}"


def key_file(tmp_path, name="key"):
    p = pathlib.Path(tmp_path) / name
    p.write_bytes(os.urandom(16))
    p.chmod(0o600)
    return p


class Node:
    """A python-can node on the tests' bus: it hears every frame (a thread), and sends (frame_id, bytes)."""

    def __init__(self, auth=None):
        self.bus = can.Bus(interface="udp_multicast", channel=GROUP, port=PORT, fd=True)
        self.auth, self.heard, self.state_step, self.stop = auth, [], None, False
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=self._listen, daemon=True)
        self.thread.start()

    def _listen(self):
        while not self.stop:
            msg = self.bus.recv(timeout=0.05)
            if msg is None:
                continue
            frame = (msg.arbitration_id, bytes(msg.data))
            with self.lock:
                self.heard.append(frame)
                if self.auth:
                    self.auth.observe(*frame)
            if frame[0] == MSG["JointState"].frame_id:
                self.state_step = MSG["JointState"].decode(frame[1])["Step"]

    def send(self, frame_id, data, tag=None):
        """The frame, then (auth) its genuine tag, or the given tag bytes, or none (tag=False). Returns the tag."""
        fd = len(data) > 8
        self.bus.send(
            can.Message(arbitration_id=frame_id, data=data, is_fd=fd, bitrate_switch=fd, is_extended_id=False)
        )
        if tag is None and self.auth:
            with self.lock:
                tag_id, tag = self.auth.tag(frame_id, data)
        if tag:
            self.bus.send(
                can.Message(
                    arbitration_id=MSG["AuthTag"].frame_id,
                    data=tag,
                    is_fd=True,
                    bitrate_switch=True,
                    is_extended_id=False,
                )
            )
        return tag

    def close(self):
        self.stop = True
        self.thread.join()
        self.bus.shutdown()


def forged_tag(frame_id, data, session, count, rng):
    """A tag as a node without the key makes it: every field right but the MAC."""
    values = {
        "ProtectedCounter": data[2],
        "ProtectedId": frame_id,
        "Session": session,
        "Count": count,
        "MacLo": int(rng.integers(0, 1 << 32)),
        "MacHi": int(rng.integers(0, 1 << 32)),
    }
    return protocol.encode(DB, "AuthTag", values, count % 256)


def session_on_the_wire(node):
    """The Session any node reads off an AuthTag (it is not secret)."""
    with node.lock:
        tags = [d for i, d in node.heard if i == MSG["AuthTag"].frame_id]
    return int(MSG["AuthTag"].decode(tags[-1])["Session"]) if tags else 0


class Plant:
    """varimp_plant on the tests' bus, its ground truth into a log file; summary and joint angles at the end."""

    def __init__(self, scene, key, *args):
        self.dir = pathlib.Path(tempfile.mkdtemp(prefix="varimp-auth-"))
        self.log = self.dir / "gt.lcm"
        auth = ["--auth-key", str(key)] if key else []
        cmd = [str(BIN / "varimp_plant"), "--can", URI, "--lcm", f"file://{self.log}?mode=w", "--scene", str(scene)]
        self.p = subprocess.Popen([*cmd, *auth, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def finish(self, timeout=60):
        import lcm

        from varimp import ground_truth_t

        out, err = self.p.communicate(timeout=timeout)
        assert self.p.returncode == 0, err
        q = [ground_truth_t.decode(e.data).q_rad for e in lcm.EventLog(str(self.log), "r")]
        return run_summary.from_stdout("plant", out), np.array(q)


def ctrl(key, *args):
    auth = ["--auth-key", str(key)] if key else []
    cmd = [str(BIN / "varimp_ctrl"), "--can", URI, "--no-lcm", "--idle-exit-s", "2", *auth, *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(cond, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not cond():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def rogue_commands(rogue, auth_on, seconds, rng):
    """TorqueCommands for the state the rogue heard last, joint 1's torque ramped at 500 Nm/s (under the plant's
    rate limit) to 4 Nm, at ~500 Hz; with a forged tag after each when the bus is authenticated. Returns the tags."""
    tags, tau, t_end = 0, 0.0, time.monotonic() + seconds
    count = 1 << 20
    while time.monotonic() < t_end:
        if rogue.state_step is None:
            time.sleep(0.001)
            continue
        tau = min(tau + 1.0, 4.0)
        values = {"StateStep": rogue.state_step, "Tau1": tau, "CmdMode": 1}
        data = protocol.encode(DB, "TorqueCommand", values, tags % 256)
        tag = (
            forged_tag(MSG["TorqueCommand"].frame_id, data, session_on_the_wire(rogue), count + tags, rng)
            if auth_on
            else False
        )
        rogue.send(MSG["TorqueCommand"].frame_id, data, tag)
        tags += 1
        time.sleep(0.002)
    return tags


@pytest.mark.netns_only
@pytest.mark.realtime
@pytest.mark.parametrize("authenticated", [True, False], ids=["with-key", "without-key"])
def test_a_rogue_without_the_key_cannot_move_the_arm(tmp_path, authenticated):
    """No controller: the plant runs in real time and the rogue is the only node that commands. Without
    authentication its commands drive joint 1 (the test's own proof that the rogue would move the arm); with it
    every one is refused and counted, and the arm stays where it started."""
    rng = np.random.default_rng(29)
    key = key_file(tmp_path) if authenticated else None
    rogue = Node()
    try:
        plant = Plant(SCENES / "free.toml", key, "--duration-s", "2.5", "--watchdog-ms", "50")
        wait_for(lambda: rogue.state_step is not None)
        sent = rogue_commands(rogue, authenticated, 1.5, rng)
        s, q = plant.finish()
    finally:
        rogue.close()
    moved = np.max(np.abs(q - q[0]), axis=0)
    print(
        f"rogue: {sent} commands sent; plant: {s['commands']} accepted, {s.get('auth_refused')} refused by tags; "
        f"joint 1 moved {moved[0]:.2e} rad"
    )
    if authenticated:
        assert s["commands"] == 0 and s["auth_refused"] >= sent > 300, (s, sent)
        assert np.all(moved < 1e-3), moved
    else:
        assert s["commands"] > 300 and moved[0] > 0.05, (s, moved)


@pytest.mark.netns_only
def test_a_rogue_stops_the_arm_but_only_a_key_holder_releases_it(tmp_path):
    """Paced lock-step (the steps at the wall clock's pace) with a holding controller: the rogue's EmergencyStop
    (no tag) brakes the arm at once and is counted as unauthenticated; its release with a forged tag is refused;
    a key holder's release (varimp_tools.frame_auth) is taken."""
    key = key_file(tmp_path)
    rng = np.random.default_rng(7)
    rogue, holder = Node(), Node(frame_auth.Auth(frame_auth.load_key(key)))
    stop_id = MSG["EmergencyStop"].frame_id
    try:
        plant = Plant(SCENES / "free.toml", key, "--lockstep", "--pace", "1", "--duration-s", "3")
        c = ctrl(key, "--lockstep")
        wait_for(lambda: holder.auth.session is not None and (rogue.state_step or 0) > 200)
        stop = protocol.encode(DB, "EmergencyStop", {"Source": 3, "Reason": 9, "Active": 1}, 0)
        rogue.send(stop_id, stop, False)
        wait_for(lambda: (rogue.state_step or 0) > 900)
        release = protocol.encode(DB, "EmergencyStop", {"Source": 3, "Reason": 9, "Active": 0}, 1)
        rogue.send(stop_id, release, forged_tag(stop_id, release, session_on_the_wire(rogue), 1 << 24, rng))
        wait_for(lambda: (rogue.state_step or 0) > 1600)
        braked_still = MSG["JointState"].decode(_last_state(rogue), decode_choices=False)
        holder.send(stop_id, protocol.encode(DB, "EmergencyStop", {"Source": 3, "Reason": 9, "Active": 0}, 2))
        s, _ = plant.finish()
        assert c.wait(timeout=30) == 0
    finally:
        rogue.close()
        holder.close()
    assert int(braked_still["PlantMode"]) & 1, "the forged release released the brake"
    assert 200 < s["brake_step"] < 900 and s["resets"] == 1, s
    assert s["unauth_stops"] == 1 and s["auth_refused"] >= 1, s


def _last_state(node):
    with node.lock:
        return next(d for i, d in reversed(node.heard) if i == MSG["JointState"].frame_id)


def record_run(tmp_path, key):
    """Every frame of a paced lock-step hold run (plant and controller with the key), as the bus carried it."""
    recorder = Node()
    try:
        plant = Plant(SCENES / "free.toml", key, "--lockstep", "--pace", "1", "--duration-s", "1")
        c = ctrl(key, "--lockstep")
        plant.finish()
        assert c.wait(timeout=30) == 0
        time.sleep(0.1)
    finally:
        recorder.close()
    return recorder.heard


@pytest.mark.netns_only
@pytest.mark.realtime
def test_a_replayed_recording_is_refused(tmp_path):
    """The controller's authenticated commands of one run, replayed in order to the next run's plant (real time, no
    controller): not one is taken (another session), and each is counted; then, within that run, a key holder's
    genuine wrenches are taken once and their replays refused."""
    key = key_file(tmp_path)
    recording = record_run(tmp_path, key)
    tc_id, tag_id = MSG["TorqueCommand"].frame_id, MSG["AuthTag"].frame_id
    pairs = [
        (recording[i][1], recording[i + 1][1])
        for i in range(len(recording) - 1)
        if recording[i][0] == tc_id and recording[i + 1][0] == tag_id
    ]
    assert len(pairs) > 900
    replayer, holder = Node(), Node(frame_auth.Auth(frame_auth.load_key(key)))
    try:
        plant = Plant(SCENES / "push_can.toml", key, "--duration-s", "3", "--watchdog-ms", "50")
        wait_for(lambda: holder.auth.session is not None)
        for data, tag in pairs[:600]:
            replayer.send(tc_id, data, tag)
            time.sleep(0.001)
        ft_id = MSG["FtWrench"].frame_id
        genuine = []  # a key holder's pushes, each taken once
        for k in range(20):
            data = protocol.encode(DB, "FtWrench", {"Source": 1, "Fx": 1.0}, k)
            genuine.append((data, holder.send(ft_id, data)))
            time.sleep(0.005)
        for data, tag in genuine:  # and the same pairs again
            replayer.send(ft_id, data, tag)
            time.sleep(0.005)
        s, q = plant.finish()
    finally:
        replayer.close()
        holder.close()
    assert s["commands"] == 0, s
    assert s["human_msgs"] == 20, s
    assert s["auth_refused"] >= 600 + len(genuine), s
