"""candump shows the frames of a run and cantools decodes them with the DBC; varimp_plant and varimp_ctrl
run a lock-step scene on the bus and the plant's watchdog brakes when the commands stop."""

import json
import re
import subprocess
import sys
import time

import pytest

from conftest import BIN, ROOT, URIS, run_probe
from varimp_tools import protocol

DB = protocol.load_dbc()
LOG_LINE = re.compile(r"^\(\d+\.\d+\) vcan0 ([0-9A-F]{3,8})(##[0-9A-F]|#)([0-9A-F]*)$")


@pytest.mark.socketcan
def test_candump_shows_frames_and_cantools_decodes_them():
    dump = subprocess.Popen(["candump", "-L", "vcan0"], stdout=subprocess.PIPE, text=True)
    try:
        time.sleep(0.5)  # candump has no ready signal; it opens its socket at once
        sent = run_probe("--can", URIS["socketcan"], "send", "--count", "3", "--period-us", "1000")
        time.sleep(0.5)
    finally:
        dump.terminate()
    out, _ = dump.communicate(timeout=10)
    print(out)
    lines = out.splitlines()
    assert len(lines) == len(sent)
    for line, s in zip(lines, sent):
        m = LOG_LINE.match(line)
        assert m, line
        frame_id, sep, data = int(m.group(1), 16), m.group(2), bytes.fromhex(m.group(3))
        assert frame_id == s["id"] and data.hex() == s["data"]
        # '##F' marks CAN FD, F = flags: 1 bit-rate switch, 4 FD frame (the kernel sets it on receive)
        assert (sep != "#") == bool(s["fd"])
        if s["fd"]:
            assert int(sep[2], 16) & 0x1
        decoded = DB.decode_message(frame_id, data, decode_choices=False)
        msg = DB.get_message_by_frame_id(frame_id)
        for sig in msg.signals:
            assert abs(decoded[sig.name] - s["values"][sig.name]) <= abs(sig.scale) / 2 * (1 + 1e-9) + 1e-9
    # cantools' own command line decodes the candump log too
    r = subprocess.run(
        [sys.executable, "-m", "cantools", "decode", str(ROOT / "firmware/protocol/varimp.dbc")],
        input=out,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    for name in ("JointState(", "TorqueCommand(", "FtWrench(", "EmergencyStop("):
        assert r.stdout.count(name) == 3, name
    assert "Q1:" in r.stdout and "rad" in r.stdout


def test_lockstep_scene_and_watchdog(backend):
    """A 10 s lock-step run of the ODE plant with the trivial joint-damping controller; the controller
    stops after 5 s and the plant's watchdog brakes within 5 ms of simulated time."""
    plant = subprocess.Popen(
        [str(BIN / "varimp_plant"), "--can", URIS[backend], "--lockstep", "--duration-s", "10"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        time.sleep(0.3)  # the plant repeats its first state until a controller answers
        ctrl = subprocess.run(
            [
                str(BIN / "varimp_ctrl"),
                "--can",
                URIS[backend],
                "--lockstep",
                "--no-lcm",
                "--damping",
                "5",
                "--steps",
                "5000",
                "--idle-exit-s",
                "5",
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        p_out, p_err = plant.communicate(timeout=300)
    finally:
        if plant.poll() is None:
            plant.kill()
            plant.wait()
    assert ctrl.returncode == 0 and plant.returncode == 0, (ctrl.stderr, p_err)
    c, p = json.loads(ctrl.stdout), json.loads(p_out)
    print(c, p)
    # a frame lost on the way makes the controller answer one state later: allow a few
    assert c["answered"] == 5000 and c["rejected"] == 0
    assert p["steps"] == 10000 and 4995 <= p["commands"] <= 5000 and p["rx_rejected"] == 0
    assert 4999 <= p["last_command_step"] <= 5010
    assert 0 < p["brake_step"] - p["last_command_step"] <= 5  # steps are 1 ms of simulated time
    assert p["faults"] & 1  # the watchdog bit, latched
