"""candump shows the frames of a run and cantools decodes them with the DBC; varimp_ctrl and varimp_plant
find each other on the bus."""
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
    r = subprocess.run([sys.executable, "-m", "cantools", "decode", str(ROOT / "firmware/protocol/varimp.dbc")],
                       input=out, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    for name in ("JointState(", "TorqueCommand(", "FtWrench(", "EmergencyStop("):
        assert r.stdout.count(name) == 3, name
    assert "Q1:" in r.stdout and "rad" in r.stdout


def test_ctrl_and_plant_heartbeats(backend):
    args = ["--can", URIS[backend], "--duration-s", "1.5"]
    plant = subprocess.Popen([str(BIN / "varimp_plant"), *args], stdout=subprocess.PIPE, text=True)
    ctrl = subprocess.Popen([str(BIN / "varimp_ctrl"), *args], stdout=subprocess.PIPE, text=True)
    c_out, _ = ctrl.communicate(timeout=30)
    p_out, _ = plant.communicate(timeout=30)
    assert ctrl.returncode == 0 and plant.returncode == 0
    c, p = json.loads(c_out), json.loads(p_out)
    # 10 ms heartbeats for 1.5 s (<= 151 each); the two start a few ms apart, and UML's one CPU can stall
    # a process for milliseconds, so only loose timing bounds here
    assert 100 <= c["sent"] <= 151 and 100 <= p["sent"] <= 151
    assert c["peer_accepted"] >= 0.75 * p["sent"] and p["peer_accepted"] >= 0.75 * c["sent"]
    assert c["peer_accepted"] <= p["sent"] and p["peer_accepted"] <= c["sent"]
    assert c["rejected"] == 0
