"""The DBC's own invariants and the generator of the C signal table."""

import subprocess
import sys

from conftest import ROOT
from varimp_tools import protocol


def test_every_frame_is_guarded_and_documented():
    db = protocol.load_dbc()
    ids = [m.frame_id for m in db.messages]
    assert len(ids) == len(set(ids))
    assert {m.name for m in db.messages} >= {
        "JointState",
        "TorqueCommand",
        "FtWrench",
        "CtrlStatus",
        "PlantStatus",
        "EmergencyStop",
    }
    for m in db.messages:
        assert m.signals[0].name == "Crc" and m.signals[1].name == "Counter", m.name
        assert m.comment, m.name
        for s in m.signals:
            assert s.comment, f"{m.name}.{s.name}"
        assert m.frame_id < 0x800 and not m.is_extended_frame
    js = db.get_message_by_name("JointState")
    assert js.is_fd and js.length == 64
    assert [s.unit for s in js.signals if s.name.startswith("Q")][:7] == ["rad"] * 7
    assert not db.get_message_by_name("EmergencyStop").is_fd


def test_seal_and_crc_against_a_hand_case():
    # id 0x010, data [.., .., 07, 01, 02]: CRC-16/CCITT-FALSE of 10 00 07 01 02 (as test_frame_guard.c)
    data = protocol.seal(0x010, bytes(5)[:3] + b"\x01\x02", 7)
    assert data[2] == 7
    assert protocol.crc_ok(0x010, data)
    assert not protocol.crc_ok(0x011, data)
    from crccheck.crc import Crc16CcittFalse

    assert Crc16CcittFalse.calc(b"123456789") == 0x29B1


def test_table_generator_refuses_unguarded_frames(tmp_path):
    bad = tmp_path / "unguarded.dbc"
    bad.write_text('VERSION ""\nBS_:\nBU_: A\nBO_ 256 Foo: 8 A\n SG_ Value : 0|16@1+ (1,0) [0|65535] "" A\n')
    out = tmp_path / "table.c"
    r = subprocess.run(
        [sys.executable, "-m", "varimp_tools.dbc_ctable", str(bad), str(out)],
        cwd=ROOT / "tools",
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1
    assert "Foo" in r.stderr and "Crc" in r.stderr
    assert not out.exists()
