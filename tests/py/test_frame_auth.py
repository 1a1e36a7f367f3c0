"""Authenticated frames: the firmware's tags (firmware/protocol/frame_auth.c, through the shared library varimp-franka
loads) against the tools' (varimp_tools.frame_auth, cryptography's CMAC) both ways on random frames; the key file's
checks in the programs and the tools; a wrong key or none fails at start with a clear error on both sides; and the
closed loop with authentication gives the same logs as without, byte for byte (shm bus, LCM to files: no network).
The rogue node, replays and the stop: tests/bus/test_auth.py."""

import ctypes
import json
import os
import pathlib
import random
import re
import subprocess
import sys

import numpy as np
import pytest

from varimp_tools import frame_auth, locations, protocol, run_log
from varimp_tools.logged_run import RunFailed, remove_bus, run_logged

ROOT = pathlib.Path(__file__).resolve().parents[2]
KEYGEN = pathlib.Path(sys.executable).parent / "varimp-keygen"

LIB = ctypes.CDLL(str(locations.library("varimp_robot_link")))
AUTH_BYTES = 1 << 15  # room for a vi_frame_auth (key context 1.5 KiB, the held frames 1.2 KiB, counts)
DB = protocol.load_dbc()
OWN, ADOPT = 0, 1
VI_OK, VI_E_AUTH, VI_E_FRESH, VI_E_PENDING = 0, -12, -13, -14


class Frame(ctypes.Structure):
    _fields_ = [
        ("id", ctypes.c_uint32),
        ("len", ctypes.c_uint8),
        ("flags", ctypes.c_uint8),
        ("data", ctypes.c_uint8 * 64),
    ]


def c_frame(frame_id, data):
    f = Frame(frame_id, len(data), 3)  # FD with bit-rate switch
    f.data[: len(data)] = list(data)
    return f


def c_auth(key, role, session=0):
    a = ctypes.create_string_buffer(AUTH_BYTES)
    LIB.vi_frame_auth_init(a, key, role, ctypes.c_uint32(session))
    return a


def random_frame(rng, name):
    m = DB.get_message_by_name(name)
    values = {
        s.name: rng.uniform(s.minimum, s.maximum) if s.scale != 1 else rng.randint(int(s.minimum), int(s.maximum))
        for s in m.signals
    }
    return m.frame_id, protocol.encode(DB, name, values, rng.randrange(256))


def c_tag(a, frame_id, data):
    tag = Frame()
    assert LIB.vi_frame_auth_tag(a, ctypes.byref(c_frame(frame_id, data)), ctypes.byref(tag)) == VI_OK
    return tag.id, bytes(tag.data[: tag.len])


def c_check(a, frame_id, data, tag):
    """The firmware's verdict on frame then tag, and the frame it hands over."""
    i = DB.get_message_by_frame_id(frame_id)
    index = DB.messages.index(i)
    LIB.vi_frame_auth_on_frame(a, index, ctypes.byref(c_frame(frame_id, data)))
    held, got = ctypes.POINTER(Frame)(), ctypes.c_int()
    rc = LIB.vi_frame_auth_on_tag(a, ctypes.byref(c_frame(*tag)), ctypes.byref(held), ctypes.byref(got))
    return rc, bytes(held.contents.data[: held.contents.len]) if rc == VI_OK else None


NAMES = ("TorqueCommand", "FtWrench", "CtrlStatus", "PlantStatus")


def test_firmware_and_tools_make_and_take_each_others_tags():
    rng = random.Random(29)
    for trial in range(40):
        key = rng.randbytes(16)
        session = rng.getrandbits(32)
        plant_c, plant_py = c_auth(key, OWN, session), frame_auth.Auth(key, session=session, db=DB)
        ctrl_c, ctrl_py = c_auth(key, ADOPT), frame_auth.Auth(key, db=DB)
        # the plant's first state gives both controllers the session
        js = random_frame(rng, "JointState")
        tag = c_tag(plant_c, *js)
        assert tag == plant_py.tag(*js), trial  # same MAC, same counts, same bytes
        assert c_check(ctrl_c, *js, tag) == (VI_OK, js[1])
        assert ctrl_py.observe(*js) is None and ctrl_py.observe(*tag) == js
        for _ in range(5):
            frame = random_frame(rng, rng.choice(NAMES))
            t_c, t_py = c_tag(ctrl_c, *frame), ctrl_py.tag(*frame)
            assert t_c == t_py, (trial, frame)
            assert c_check(plant_c, *frame, t_py) == (VI_OK, frame[1])
            assert plant_py.observe(*frame) is None and plant_py.observe(*t_c) == frame
            # one flipped bit anywhere in the frame's bytes: both refuse
            bad = bytearray(frame[1])
            bad[rng.randrange(3, len(bad))] ^= 1 << rng.randrange(8)
            bad = protocol.seal(frame[0], bad, bad[2])
            t = ctrl_py.tag(*frame)
            assert c_tag(ctrl_c, *frame) == t  # the two senders stay in step
            assert c_check(plant_c, frame[0], bad, t)[0] == VI_E_AUTH
            assert plant_py.observe(frame[0], bad) is None and plant_py.observe(*t) is None
            # and a replay of an accepted pair: both refuse it as not fresh
            assert c_check(plant_c, *frame, t_py)[0] == VI_E_FRESH
            assert plant_py.observe(*frame) is None and plant_py.observe(*t_c) is None
        assert plant_py.stats == {"tags_ok": 5, "bad_mac": 5, "stale": 5}


def key_file(tmp_path, name="key", mode=0o600, size=16):
    p = tmp_path / name
    p.write_bytes(os.urandom(size))
    p.chmod(mode)
    return p


BAD_KEYS = (
    ("group", 0o640, 16, "readable or writable by others than its owner (mode 0640): chmod 600 it"),
    ("short", 0o600, 15, "15 bytes; a key is exactly 16"),
    ("long", 0o400, 17, "17 bytes; a key is exactly 16"),
)


@pytest.mark.parametrize("name, mode, size, why", BAD_KEYS)
def test_a_key_file_that_cannot_serve_is_refused_by_name(tmp_path, name, mode, size, why):
    path = key_file(tmp_path, name, mode, size)
    with pytest.raises(frame_auth.KeyFileError, match=re.escape(f"--auth-key {path}: {why}")):
        frame_auth.load_key(path)
    for prog in ("varimp_ctrl", "varimp_plant"):
        r = subprocess.run(
            [str(locations.program(prog)), "--can", "shm:never-opened", "--auth-key", str(path)],
            capture_output=True,
            text=True,
            timeout=30,
        )
        assert r.returncode == 2 and f"{prog}: --auth-key {path}: {why}" in r.stderr, (prog, r.stderr)
        assert path.read_bytes().hex() not in r.stderr + r.stdout
    missing = tmp_path / "none"
    with pytest.raises(frame_auth.KeyFileError, match="No such file"):
        frame_auth.load_key(missing)


def test_keygen_writes_an_owner_only_key_and_never_over_a_file(tmp_path):
    path = tmp_path / "k"
    assert subprocess.run([str(KEYGEN), str(path)], timeout=60).returncode == 0
    assert (path.stat().st_mode & 0o777) == 0o600 and len(frame_auth.load_key(path)) == 16
    before = path.read_bytes()
    r = subprocess.run([str(KEYGEN), str(path)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "File exists" in r.stderr and path.read_bytes() == before


def programs(tmp_path, name, plant_key, ctrl_key, steps=3000):
    """A lock-step hold run on an shm bus of its own: (plant, ctrl) CompletedProcess."""
    uri = f"shm:auth-{os.getpid()}-{name}"
    key = lambda k: ("--auth-key", str(k)) if k else ()  # noqa: E731
    plant_cmd = [
        str(locations.program("varimp_plant")),
        "--can",
        uri,
        "--lockstep",
        "--duration-s",
        str(steps / 1000),
        "--startup-wait-s",
        "3",
        *key(plant_key),
    ]
    ctrl_cmd = [
        str(locations.program("varimp_ctrl")),
        "--can",
        uri,
        "--lockstep",
        "--no-lcm",
        "--idle-exit-s",
        "2",
        *key(ctrl_key),
    ]
    try:
        plant = subprocess.Popen(plant_cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        ctrl = subprocess.run(ctrl_cmd, capture_output=True, text=True, timeout=60)
        out, err = plant.communicate(timeout=60)
    finally:
        remove_bus(uri)
    return subprocess.CompletedProcess(plant_cmd, plant.returncode, out, err), ctrl


def test_a_wrong_key_or_none_fails_at_start_with_a_clear_error_on_both_sides(tmp_path):
    a, b = key_file(tmp_path, "a"), key_file(tmp_path, "b")
    plant, ctrl = programs(tmp_path, "wrong", a, b)
    assert (
        ctrl.returncode == 1 and "failed authentication and none passed: the plant's --auth-key differs" in ctrl.stderr
    )
    assert plant.returncode == 1 and "no controller answered" in plant.stderr and "--auth-key" in plant.stderr
    plant, ctrl = programs(tmp_path, "bare-plant", None, a)
    assert ctrl.returncode == 1 and "came without authentication tags: the plant runs without --auth-key" in ctrl.stderr
    plant, ctrl = programs(tmp_path, "bare-ctrl", a, None)
    assert plant.returncode == 1 and "came without authentication tags: the controller runs without --auth-key" in (
        plant.stderr
    )
    for out in (plant.stderr, ctrl.stderr):
        assert a.read_bytes().hex() not in out
    plant, ctrl = programs(tmp_path, "same", a, a)
    assert plant.returncode == 0 and ctrl.returncode == 0, (plant.stderr, ctrl.stderr)


def logged(tmp_path, name, key):
    scene = ROOT / "sim_plant" / "scenes" / "field_linear.toml"
    config = ROOT / "firmware" / "app" / "configs" / "paper2" / "field_nonrep_adaptive.toml"
    logs = {k: tmp_path / f"{name}.{k}.lcmlog" for k in ("telemetry", "ground_truth")}
    plant, ctrl = run_logged(
        f"shm:auth-log-{os.getpid()}-{name}", scene, config, logs, ("--duration-s", "3"), auth_key=key
    )
    return logs, plant, ctrl


def wire(path, key):
    evs, raw = run_log.events(path)
    rows = [raw[off : off + n] for ch, off, n, _ in evs if ch == run_log.CHANNELS[key]]
    return np.frombuffer(b"".join(rows), dtype=run_log.wire_dtype(run_log.types()[key]))


def test_the_closed_loop_with_authentication_is_the_loop_without(tmp_path):
    """Paper 2's adaptive law in a guided run: two runs with a key (each its own session) and one without give the
    same ground truth and telemetry, byte for byte but the step's wall time; every frame was authenticated."""
    key = key_file(tmp_path)
    runs = {name: logged(tmp_path, name, k) for name, k in (("plain", None), ("auth1", key), ("auth2", key))}
    for name in ("auth1", "auth2"):
        _, plant, ctrl = runs[name]
        assert plant["auth_refused"] == ctrl["auth_refused"] == 0 and plant["rx_rejected"] == ctrl["rejected"] == 0
        assert plant["commands"] == plant["steps"] == ctrl["answered"] == 3000, (plant, ctrl)
    assert "auth_refused" not in runs["plain"][1]
    for key_ in ("ground_truth", "telemetry"):
        base = wire(runs["plain"][0][key_], key_)
        assert len(base) >= 3000
        for name in ("auth1", "auth2"):
            other = wire(runs[name][0][key_], key_)
            for field in base.dtype.names:
                if field != "step_time_us":
                    assert (
                        np.array_equal(base[field], other[field], equal_nan=True)
                        if base[field].dtype.kind == "f"
                        else (base[field].tobytes() == other[field].tobytes())
                    ), (name, key_, field)


def test_a_run_with_a_bad_key_file_fails_naming_it(tmp_path):
    bad = key_file(tmp_path, "open", mode=0o644)
    with pytest.raises(RunFailed, match="open: readable or writable by others"):
        logged(tmp_path, "badkey", bad)


def probe_a_run(tmp_path, name, probe_key, run_key):
    """varimp_canprobe recv (with probe_key) on the shm bus of a paced hold run whose programs have run_key."""
    uri = f"shm:probe-{os.getpid()}-{name}"
    prog = locations.program
    probe = subprocess.Popen(
        [
            str(prog("varimp_canprobe")),
            "--can",
            uri,
            "recv",
            "--count",
            "40",
            "--timeout-ms",
            "5000",
            "--auth-key",
            str(probe_key),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert probe.stdout.readline().startswith('{"ready"')  # the link is open: the run may start
        plant = subprocess.Popen(
            [
                str(prog("varimp_plant")),
                "--can",
                uri,
                "--lockstep",
                "--pace",
                "1",
                "--duration-s",
                "1",
                "--auth-key",
                str(run_key),
            ],
            stdout=subprocess.DEVNULL,
        )
        ctrl = subprocess.run(
            [
                str(prog("varimp_ctrl")),
                "--can",
                uri,
                "--lockstep",
                "--no-lcm",
                "--idle-exit-s",
                "1",
                "--auth-key",
                str(run_key),
            ],
            capture_output=True,
            timeout=60,
        )
        assert plant.wait(timeout=60) == 0 and ctrl.returncode == 0
        out, _ = probe.communicate(timeout=60)
    finally:
        remove_bus(uri)
    return [json.loads(line) for line in out.splitlines()]


def test_the_probe_reads_an_authenticated_bus_by_its_tags(tmp_path):
    key, other = key_file(tmp_path, "k"), key_file(tmp_path, "o")
    lines = probe_a_run(tmp_path, "same", key, key)
    frames, stats = [x for x in lines if "name" in x], lines[-1]["stats"]
    assert len(frames) == stats["accepted"] == 40 and stats["bad_auth"] == 0
    assert {f["name"] for f in frames} >= {"JointState", "TorqueCommand"} and "AuthTag" not in {
        f["name"] for f in frames
    }
    stats = probe_a_run(tmp_path, "other", other, key)[-1]["stats"]
    assert stats["accepted"] == 0 and stats["bad_auth"] > 1000, stats
