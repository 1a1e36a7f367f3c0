"""The varimp CAN protocol in Python: the DBC through cantools, plus the frame guard of every frame
(Crc over the ID and bytes 2.., Counter in byte 2; see firmware/protocol/frame_guard.h).
The CRC is crccheck's CRC-16/CCITT-FALSE, independent of the firmware's implementation."""

import pathlib

import cantools
from crccheck.crc import Crc16CcittFalse

from varimp_tools import locations

DBC_PATH = locations.data("dbc")


def load_dbc(path=DBC_PATH):
    if not pathlib.Path(path).is_file():
        raise FileNotFoundError(f"{path}: the varimp DBC is not there (programs and data: {locations.where()})")
    return cantools.database.load_file(str(path))


def frame_crc(frame_id, data):
    """CRC-16/CCITT-FALSE over the ID as two little-endian bytes, then data[2:]."""
    return Crc16CcittFalse.calc(bytes([frame_id & 0xFF, (frame_id >> 8) & 0xFF]) + bytes(data[2:]))


def seal(frame_id, data, counter):
    """data with Counter = counter and the matching Crc written in (returns a new bytes object)."""
    b = bytearray(data)
    b[2] = counter & 0xFF
    crc = frame_crc(frame_id, b)
    b[0], b[1] = crc & 0xFF, crc >> 8
    return bytes(b)


def crc_ok(frame_id, data):
    return len(data) >= 3 and (data[0] | (data[1] << 8)) == frame_crc(frame_id, data)


def encode(db, name, values, counter):
    """Sealed payload of message `name` with the given physical values (missing signals are 0)."""
    m = db.get_message_by_name(name)
    full = {s.name: 0 for s in m.signals}
    full.update(values)
    full["Crc"] = 0
    full["Counter"] = 0
    return seal(m.frame_id, m.encode(full, scaling=True, strict=True), counter)


def values(db, message, signal):
    """The value table (VAL_) of a signal as {name: value}: fault bits, modes, states by the DBC's names
    (the firmware's enums are generated from the same tables: varimp_tools.dbc_codes)."""
    choices = db.get_message_by_name(message).get_signal_by_name(signal).choices or {}
    return {str(name): int(value) for value, name in choices.items()}


def door_phases(db):
    """The door task's phases {name: code} (APPROACH 0 .. DONE 4): CtrlStatus.State's table less one, as the
    firmware's vi_door_phase is generated (telemetry state carries the phase, CtrlStatus.State the phase + 1)."""
    return {name: v - 1 for name, v in values(db, "CtrlStatus", "State").items() if name != "NONE"}


def bit_names(table, bits):
    """Names of the single-bit entries of a value table set in bits (multi-bit entries are left out)."""
    return [name for name, v in table.items() if v and not v & (v - 1) and int(bits) & v]


def parse_can_uri(uri):
    """The C programs' --can URI for python-can: socketcan:IFACE -> ("socketcan", IFACE, None, None),
    udpmc:GROUP:PORT[:TTL] -> ("udp_multicast", GROUP, PORT, TTL or 1: python-can's hop_limit). ValueError
    naming the URI otherwise."""
    kind, _, rest = uri.partition(":")
    if kind == "socketcan" and rest and ":" not in rest:
        return "socketcan", rest, None, None
    if kind == "udpmc":
        parts = rest.split(":")
        if (
            len(parts) in (2, 3)
            and parts[0]
            and all(p.isdigit() for p in parts[1:])
            and 0 < int(parts[1]) < 65536
            and (len(parts) == 2 or int(parts[2]) <= 255)
        ):
            return "udp_multicast", parts[0], int(parts[1]), int(parts[2]) if len(parts) == 3 else 1
    raise ValueError(
        f"--can {uri!r}: expected socketcan:IFACE (e.g. socketcan:vcan0) or udpmc:GROUP:PORT[:TTL] "
        "(e.g. udpmc:239.74.163.2:43113; TTL 0 keeps it on this host)"
    )
