"""The C CAN link against python-can, both ways, on SocketCAN (vcan0) and udp_multicast, with classic and
64-byte CAN FD frames; malformed input is refused, counted, and the link keeps working."""

import json
import socket
import struct
import subprocess
import time

import can
import msgpack
import pytest
from can.interfaces.udp_multicast.utils import pack_message

from conftest import BIN, GROUP, PORT, TESTBIN, URIS, python_bus, run_probe
from varimp_tools import protocol

DB = protocol.load_dbc()


def assert_matches_probe(sent, msg):
    """msg (received by python-can) is the frame the probe reports it sent, and cantools decodes it to
    the probe's values within half a step of each signal's resolution."""
    assert msg.arbitration_id == sent["id"] and not msg.is_extended_id
    assert bytes(msg.data).hex() == sent["data"]
    m = DB.get_message_by_frame_id(sent["id"])
    assert msg.is_fd == m.is_fd == bool(sent["fd"])
    assert msg.bitrate_switch == m.is_fd
    assert len(msg.data) == m.length
    assert protocol.crc_ok(msg.arbitration_id, msg.data), f"{m.name}: CRC"
    decoded = m.decode(bytes(msg.data), decode_choices=False)
    for s in m.signals:
        want = sent["values"][s.name]
        assert abs(decoded[s.name] - want) <= abs(s.scale) / 2 * (1 + 1e-9) + 1e-12 * abs(want), (m.name, s.name)


def test_c_to_python(backend):
    rounds = 5
    with python_bus(backend) as bus:
        sent = run_probe("--can", URIS[backend], "send", "--count", str(rounds), "--period-us", "2000", "--seed", "7")
        assert len(sent) == rounds * len(DB.messages)
        got = []
        while len(got) < len(sent):
            msg = bus.recv(timeout=5.0)
            assert msg is not None, f"only {len(got)} of {len(sent)} frames arrived"
            got.append(msg)
    counters = {}
    for s, msg in zip(sent, got):
        assert_matches_probe(s, msg)
        counters.setdefault(s["id"], []).append(msg.data[2])
    for frame_id, seq in counters.items():
        assert seq == list(range(rounds)), hex(frame_id)
    assert any(len(m.data) == 64 and m.is_fd for m in got) and any(not m.is_fd for m in got)


def test_udpmc_datagrams_are_python_cans_bytes():
    """Every datagram the C link sends is byte for byte what python-can's pack_message writes."""
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    rx.bind((GROUP, PORT))
    rx.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, socket.inet_aton(GROUP) + struct.pack("@I", 0))
    rx.settimeout(5.0)
    try:
        sent = run_probe("--can", URIS["udpmc"], "send", "--count", "2", "--period-us", "0")
        for s in sent:
            datagram, _ = rx.recvfrom(1024)
            fields = msgpack.unpackb(datagram, raw=False)
            msg = can.Message(
                timestamp=fields["timestamp"],
                arbitration_id=s["id"],
                is_extended_id=False,
                data=bytes.fromhex(s["data"]),
                is_fd=bool(s["fd"]),
                bitrate_switch=bool(s["fd"]),
                channel=None,
            )
            assert datagram == pack_message(msg), s["name"]
    finally:
        rx.close()


def frame(name, counter, length=None, fd=None, corrupt=False, **values):
    m = DB.get_message_by_name(name)
    data = bytearray(protocol.encode(DB, name, values, counter))
    if length is not None:
        data = bytearray(protocol.seal(m.frame_id, data[:length] + bytes(max(0, length - len(data))), counter))
    if corrupt:
        data[10 % len(data)] ^= 0x40
    is_fd = m.is_fd if fd is None else fd
    return can.Message(
        arbitration_id=m.frame_id, is_extended_id=False, data=bytes(data), is_fd=is_fd, bitrate_switch=is_fd
    )


def test_python_to_c_with_bad_frames(backend):
    joints = (
        {f"Q{i}": 0.1 * i - 0.35 for i in range(1, 8)}
        | {f"Qd{i}": -0.02 * i for i in range(1, 8)}
        | {f"TauJ{i}": 1.25 * i for i in range(1, 8)}
        | {"Step": 123456}
    )
    good = [
        frame("JointState", 0, **joints),
        frame("JointState", 1, **{**joints, "Step": 123457}),
        frame("EmergencyStop", 0, Source=3, Reason=9, Active=1),
        frame("JointState", 2, **{**joints, "Q4": -2.5, "Step": 123458}),
        frame("TorqueCommand", 0, **{f"Tau{i}": -0.5 * i for i in range(1, 8)}, StateStep=123458, CmdMode=1),
    ]
    bad = [
        frame("JointState", 1, length=48),  # FD frame of the wrong length
        frame("JointState", 1, corrupt=True, **joints),  # bad CRC
        frame("TorqueCommand", 5, length=8, fd=False),  # classic frame where the DBC has FD
        can.Message(arbitration_id=0x555, is_extended_id=False, data=bytes(8)),
    ]  # not in the DBC
    probe = subprocess.Popen(
        [
            str(BIN / "varimp_canprobe"),
            "--can",
            URIS[backend],
            "recv",
            "--count",
            str(len(good)),
            "--timeout-ms",
            "15000",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert "ready" in json.loads(probe.stdout.readline())
        with python_bus(backend) as bus:
            bus.send(good[0])
            for b in bad[:2]:
                bus.send(b)
            bus.send(good[1])
            if backend == "udpmc":  # garbage datagrams straight onto the group
                tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
                tx.sendto(b"\x00\xffnot msgpack at all", (GROUP, PORT))
                mismatch = msgpack.packb(
                    {"arbitration_id": 0x100, "is_extended_id": False, "dlc": 9, "data": bytes(8)}, use_bin_type=True
                )
                tx.sendto(mismatch, (GROUP, PORT))
                tx.close()
            for b in bad[2:]:
                bus.send(b)
            for g in good[2:]:
                bus.send(g)
                time.sleep(0.01)
        out, _ = probe.communicate(timeout=20)
    finally:
        if probe.poll() is None:
            probe.kill()
            probe.wait()
    assert probe.returncode == 0
    lines = [json.loads(line) for line in out.splitlines()]
    stats = lines[-1]["stats"]
    accepted = [l for l in lines if "values" in l]
    rejected = [l["rejected"] for l in lines if "rejected" in l]
    assert [a["id"] for a in accepted] == [g.arbitration_id for g in good]
    for a, g in zip(accepted, good):
        ref = DB.decode_message(g.arbitration_id, bytes(g.data), decode_choices=False)
        assert a["values"] == pytest.approx({k: float(v) for k, v in ref.items()}, rel=0, abs=0)
    assert sorted(rejected) == sorted(["VI_E_LENGTH", "VI_E_CRC", "VI_E_LENGTH", "VI_E_UNKNOWN_ID"])
    assert stats["accepted"] == 5 and stats["bad_length"] == 2 and stats["bad_crc"] == 1
    assert stats["unknown_id"] == 1 and stats["bad_counter"] == 0
    assert stats["link"]["rx_malformed"] == (2 if backend == "udpmc" else 0)


def test_batches_of_frames(backend):
    """The link's batched send and receive, and on udpmc the kernel filter of our own datagrams
    (tests/c/test_can_link_batch.c, CMocka)."""
    uri = URIS[backend].rsplit(":", 1)[0] + ":43141" if backend == "udpmc" else URIS[backend]
    r = subprocess.run(
        [str(TESTBIN / "test_can_link_batch")],
        capture_output=True,
        text=True,
        timeout=60,
        env={**__import__("os").environ, "VARIMP_TEST_CAN_URI": uri},
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "PASSED" in r.stdout + r.stderr and "FAILED" not in r.stdout + r.stderr
