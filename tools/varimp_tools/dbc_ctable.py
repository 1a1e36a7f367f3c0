"""Generate the C signal table of the DBC (build step; never edit the output by hand).

cantools' generate_c_source gives one pack/unpack function per message and one encode/decode per signal.
This adds a table over them: every message with its ID, length, signal names, units and ranges, and
pack/unpack wrappers over arrays of physical values in DBC signal order. Tools, the CAN probe and the
codec test use it to handle any DBC frame by name, while the generated codec still does all the bit work.
"""

import argparse
import pathlib
import sys

import cantools
from cantools.database.can.c_source import camel_to_snake_case

from varimp_tools import add_version, atomic

MAX_MESSAGES = 16  # VI_FRAME_MAX_MESSAGES in firmware/protocol/frame_codec.h
MAX_SIGNALS = 32  # VI_DBC_MAX_SIGNALS in firmware/protocol/dbc_table.h


def check_guard_layout(dbc_path, m):
    """Every varimp frame starts with Crc (bits 0..15) and Counter (bits 16..23): frame_guard.h relies on it."""
    sigs = m.signals
    ok = (
        len(sigs) >= 2
        and sigs[0].name == "Crc"
        and sigs[0].start == 0
        and sigs[0].length == 16
        and sigs[1].name == "Counter"
        and sigs[1].start == 16
        and sigs[1].length == 8
        and sigs[0].byte_order == "little_endian"
        and sigs[1].byte_order == "little_endian"
    )
    if not ok:
        raise ValueError(f"{dbc_path}: message {m.name}: first signals must be Crc 0|16@1+ and Counter 16|8@1+")
    if len(sigs) > MAX_SIGNALS:
        raise ValueError(f"{dbc_path}: message {m.name}: {len(sigs)} signals, at most {MAX_SIGNALS}")


def raw_min(s):
    return -(1 << (s.length - 1)) if s.is_signed else 0


def raw_max(s):
    return (1 << (s.length - 1)) - 1 if s.is_signed else (1 << s.length) - 1


def c_double(x):
    return repr(float(x))


def generate(dbc_path, database_name):
    db = cantools.database.load_file(str(dbc_path))
    out = [
        f"/* Generated from {pathlib.Path(dbc_path).name} by tools/varimp_tools/dbc_ctable.py. Do not edit. */",
        "#include <math.h>",
        "#include <stddef.h>",
        f'#include "{database_name}.h"',
        '#include "protocol/dbc_table.h"',
        '#include "protocol/varimp_frames.h"',
        '#include "common/vi_error.h"',
        "",
    ]
    entries = []
    if len(db.messages) > MAX_MESSAGES:
        raise ValueError(f"{dbc_path}: {len(db.messages)} messages, the firmware holds at most {MAX_MESSAGES}")
    for m in db.messages:
        check_guard_layout(dbc_path, m)
        msg = camel_to_snake_case(m.name)
        fn = f"{database_name}_{msg}"
        sigs = m.signals
        out.append(f"static const vi_dbc_signal {msg}_signals[{len(sigs)}] = {{")
        for s in sigs:
            lo = s.minimum if s.minimum is not None else float("-inf")
            hi = s.maximum if s.maximum is not None else float("inf")
            out.append(
                f'    {{"{s.name}", "{s.unit or ""}", {c_double(s.scale)}, {c_double(s.offset)}, '
                f"{c_double(lo)}, {c_double(hi)}}},"
            )
        out.append("};\n")
        out.append(f"static int {msg}_pack_phys(const double *phys, uint8_t *dst, size_t size)\n{{")
        out.append(f"    struct {fn}_t m;")
        for i, s in enumerate(sigs):
            sn = camel_to_snake_case(s.name)
            out.append(f"    if (!isfinite(phys[{i}])) return VI_E_NONFINITE;")
            # cantools' own strict check allows |scale| * 1e-6 beyond the DBC range (the grid's ends are
            # not always exact in binary); the raw check then guards the bit width.
            tol = abs(s.scale) * 1e-6
            lo = s.minimum if s.minimum is not None else raw_min(s) * s.scale + s.offset
            hi = s.maximum if s.maximum is not None else raw_max(s) * s.scale + s.offset
            out.append(
                f"    if (!(phys[{i}] >= {c_double(lo - tol)} && phys[{i}] <= {c_double(hi + tol)})) return VI_E_RANGE;"
            )
            out.append(f"    m.{sn} = {fn}_{sn}_encode(phys[{i}]);")
            out.append(f"    if (!{fn}_{sn}_is_in_range(m.{sn})) return VI_E_RANGE;")
        out.append(f"    return {fn}_pack(dst, &m, size) == {m.length} ? VI_OK : VI_E_LENGTH;\n}}\n")
        out.append(f"static int {msg}_unpack_phys(double *phys, const uint8_t *src, size_t size)\n{{")
        out.append(f"    struct {fn}_t m;")
        out.append(f"    if (size != {m.length}u) return VI_E_LENGTH;")
        out.append(f"    if ({fn}_unpack(&m, src, size) != 0) return VI_E_LENGTH;")
        for i, s in enumerate(sigs):
            sn = camel_to_snake_case(s.name)
            out.append(f"    phys[{i}] = {fn}_{sn}_decode(m.{sn});")
        out.append("    return VI_OK;\n}\n")
        cycle = m.cycle_time or 0
        entries.append(
            f'    {{"{m.name}", {m.frame_id}u, {m.length}u, {1 if m.is_fd else 0}, {cycle}u, '
            f"{len(sigs)}u, {msg}_signals, {msg}_pack_phys, {msg}_unpack_phys}},"
        )
    out.append(f"const vi_dbc_message vi_dbc_messages[{len(entries)}] = {{")
    out.extend(entries)
    out.append("};")
    out.append(f"const size_t vi_dbc_message_count = {len(entries)}u;")
    # the typed frames (dbc_frames.py) index this table: both are generated from the same DBC
    out.append(
        "_Static_assert(sizeof vi_dbc_messages / sizeof vi_dbc_messages[0] == VI_DBC_MESSAGE_COUNT, "
        '"the typed frames and the signal table come from different DBCs");'
    )
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_version(ap)
    ap.add_argument("dbc", help="the DBC file (firmware/protocol/varimp.dbc)")
    ap.add_argument("output", help="the C file to write")
    ap.add_argument(
        "--database-name", default="varimp_dbc", help="prefix cantools generate_c_source used (default: varimp_dbc)"
    )
    a = ap.parse_args(argv)
    try:
        text = generate(a.dbc, a.database_name)
    except (OSError, ValueError, cantools.database.UnsupportedDatabaseFormatError) as e:
        print(f"dbc_ctable: cannot read {a.dbc}: {e}", file=sys.stderr)
        return 1
    atomic.write_text(a.output, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
