"""Bus load of the varimp CAN protocol, computed from the DBC with worst-case bit stuffing.

For every periodic message (GenMsgCycleTime > 0) it adds frame time / cycle time, for
  - CAN FD: arbitration at --nominal-bitrate (default 1 Mbit/s), data phase at --data-bitrate (default
    5 Mbit/s, bit-rate switch on for FD frames of the DBC, off for its classic frames), and
  - classic CAN at --nominal-bitrate, each message sent as ceil(length / 8) frames of 8 bytes.
Event-driven messages (cycle time 0, e.g. EmergencyStop) are listed but not part of the cycle's load.

Worst-case frame lengths in bits, 11-bit identifiers (ISO 11898-1:2015; conservative: the BRS bit and the
CRC delimiter count at the nominal rate):
  classic, n data bytes:  47 + 8n + floor((34 + 8n - 1) / 4)
  CAN FD, n data bytes:   nominal  17 (SOF..BRS) + 4 stuff + 13 (CRC delimiter, ACK, EOF, IFS)
                          data     1 (ESI) + 4 (DLC) + 8n + dynamic stuff + 4 (stuff count) + CRC (17 for
                                   n <= 16, else 21) + ceil((4 + CRC) / 4) fixed stuff bits,
                          with dynamic stuff = floor((22 + 8n - 1) / 4) - 4 over SOF..data.
"""

import argparse
import math
import pathlib
import sys

import cantools

from varimp_tools import add_version, locations, strict_json

FD_ARBITRATION_BITS = 17
FD_TAIL_BITS = 13


def classic_frame_bits(n):
    if not 0 <= n <= 8:
        raise ValueError(f"a classic frame carries 0..8 bytes, not {n}")
    return 47 + 8 * n + (34 + 8 * n - 1) // 4


def fd_frame_bits(n):
    """(bits at the nominal rate, bits at the data rate) of one CAN FD frame with n data bytes."""
    if n not in (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64):
        raise ValueError(f"{n} bytes is not a CAN FD frame length")
    arbitration_stuff = (FD_ARBITRATION_BITS - 1) // 4
    stuffed = FD_ARBITRATION_BITS + 5 + 8 * n
    data_stuff = (stuffed - 1) // 4 - arbitration_stuff
    crc = 17 if n <= 16 else 21
    fixed_stuff = math.ceil((4 + crc) / 4)
    nominal = FD_ARBITRATION_BITS + arbitration_stuff + FD_TAIL_BITS
    data = 1 + 4 + 8 * n + data_stuff + 4 + crc + fixed_stuff
    return nominal, data


def frame_time_us(m, nominal_bps, data_bps):
    """(CAN FD bus time, classic bus time, classic frames) of one message [us]."""
    if m.is_fd:
        nom, dat = fd_frame_bits(m.length)
        fd_us = 1e6 * (nom / nominal_bps + dat / data_bps)
    else:
        fd_us = 1e6 * classic_frame_bits(m.length) / nominal_bps
    frames = max(1, math.ceil(m.length / 8))
    full, rest = divmod(m.length, 8)
    bits = full * classic_frame_bits(8) + (classic_frame_bits(rest) if rest else 0)
    if m.length == 0:
        bits = classic_frame_bits(0)
    return fd_us, 1e6 * bits / nominal_bps, frames


def report(dbc, nominal_bps=1e6, data_bps=5e6):
    db = cantools.database.load_file(str(dbc))
    rows, fd_load, classic_load = [], 0.0, 0.0
    for m in sorted(db.messages, key=lambda m: m.frame_id):
        fd_us, classic_us, frames = frame_time_us(m, nominal_bps, data_bps)
        cycle = m.cycle_time or 0
        row = dict(
            name=m.name,
            id=m.frame_id,
            bytes=m.length,
            fd=bool(m.is_fd),
            cycle_ms=cycle,
            fd_frame_us=round(fd_us, 3),
            classic_frames=frames,
            classic_us=round(classic_us, 3),
        )
        if cycle > 0:
            row["fd_load_percent"] = 100.0 * fd_us / (cycle * 1000.0)
            row["classic_load_percent"] = 100.0 * classic_us / (cycle * 1000.0)
            fd_load += row["fd_load_percent"]
            classic_load += row["classic_load_percent"]
        rows.append(row)
    if not any(r.get("fd_load_percent") is not None for r in rows):
        raise ValueError("no periodic message (GenMsgCycleTime > 0) to compute a cycle load from")
    # with --auth-key every frame is followed by its AuthTag (firmware/protocol/frame_auth.h): one more frame per
    # periodic frame, at its rate (a DBC without the tag: nothing added)
    tag = next((m for m in db.messages if m.name == "AuthTag"), None)
    tag_us = frame_time_us(tag, nominal_bps, data_bps)[0] if tag else 0.0
    auth_load = sum(100.0 * tag_us / (r["cycle_ms"] * 1000.0) for r in rows if r["cycle_ms"] > 0)
    return dict(
        dbc=str(dbc),
        nominal_bitrate=nominal_bps,
        data_bitrate=data_bps,
        messages=rows,
        fd_load_percent=fd_load,
        classic_load_percent=classic_load,
        fd_load_with_auth_percent=fd_load + auth_load,
    )


def print_table(r, out=sys.stdout):
    out.write(f"Bus load of {r['dbc']} (worst-case bit stuffing)\n")
    out.write(
        f"CAN FD: {r['nominal_bitrate'] / 1e6:g} Mbit/s arbitration, {r['data_bitrate'] / 1e6:g} Mbit/s data; "
        f"classic CAN: {r['nominal_bitrate'] / 1e6:g} Mbit/s\n\n"
    )
    out.write(
        f"{'message':<16}{'id':>7}{'bytes':>7}{'cycle':>8}{'FD us':>9}{'FD %':>8}"
        f"{'classic':>9}{'cl. us':>9}{'cl. %':>9}\n"
    )
    for m in r["messages"]:
        cyc = f"{m['cycle_ms']} ms" if m["cycle_ms"] else "event"
        fdp = f"{m['fd_load_percent']:.2f}" if "fd_load_percent" in m else "-"
        clp = f"{m['classic_load_percent']:.2f}" if "classic_load_percent" in m else "-"
        out.write(
            f"{m['name']:<16}{hex(m['id']):>7}{m['bytes']:>7}{cyc:>8}{m['fd_frame_us']:>9.1f}{fdp:>8}"
            f"{m['classic_frames']:>9}{m['classic_us']:>9.1f}{clp:>9}\n"
        )
    out.write(
        f"\nwhole cycle at 1 kHz: CAN FD {r['fd_load_percent']:.1f} %   classic CAN {r['classic_load_percent']:.1f} %\n"
        f"with --auth-key (an AuthTag after every frame): CAN FD {r['fd_load_with_auth_percent']:.1f} %\n"
    )


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Bus load of the DBC's periodic traffic, worst-case bit stuffing.",
        epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_version(ap)
    ap.add_argument("dbc", nargs="?", default=str(locations.data("dbc")), help="DBC file (default: %(default)s)")
    ap.add_argument("--nominal-bitrate", type=float, default=1e6, help="arbitration/classic bit rate [bit/s]")
    ap.add_argument("--data-bitrate", type=float, default=5e6, help="CAN FD data-phase bit rate [bit/s]")
    ap.add_argument(
        "--limit-percent",
        type=float,
        default=50.0,
        help="exit 1 when the CAN FD load reaches this (default: %(default)s)",
    )
    ap.add_argument("--json", metavar="FILE", help="also write the report as JSON to FILE")
    a = ap.parse_args(argv)
    if not (a.nominal_bitrate > 0 and a.data_bitrate > 0):
        ap.error("bit rates must be positive")
    try:
        r = report(a.dbc, a.nominal_bitrate, a.data_bitrate)
    except (OSError, ValueError, cantools.database.UnsupportedDatabaseFormatError) as e:
        print(f"busload: {a.dbc}: {e}", file=sys.stderr)
        return 2
    print_table(r)
    if a.json:
        path = pathlib.Path(a.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        strict_json.write(path, r)
    if r["fd_load_percent"] >= a.limit_percent:
        print(
            f"busload: CAN FD load {r['fd_load_percent']:.1f} % reaches the limit of {a.limit_percent:g} %",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
