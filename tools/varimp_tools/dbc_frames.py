"""Generate the typed frame layer of the DBC (build step; never edit the output by hand).

One C struct per DBC message with a named field per signal (physical units as in the DBC; a series
Name1..NameN becomes an array Name[N]), pack into a sealed frame and read from the array of physical values
that vi_frame_accept returns, the message's index in vi_dbc_messages, and an enum per value table (VAL_).
Controller, plant and probe use these instead of looking signals up by string, so renaming a DBC signal is
a compile error, not a start-up one. Crc and Counter are left out: frame_codec seals and checks them.
"""

import argparse
import pathlib
import re
import sys

import cantools
from cantools.database.can.c_source import camel_to_snake_case

from varimp_tools import add_version, atomic
from varimp_tools.dbc_ctable import raw_max, raw_min

GUARD_SIGNALS = ("Crc", "Counter")


def fields(m):
    """[(field, [signal indices], first signal)] in DBC order: Name1..NameN (N >= 2) grouped as an array."""
    out, i, sigs = [], 0, m.signals
    while i < len(sigs):
        s = sigs[i]
        if s.name in GUARD_SIGNALS:
            i += 1
            continue
        g = re.fullmatch(r"(.*[A-Za-z_])1", s.name)
        run = [i]
        if g:
            while i + len(run) < len(sigs) and sigs[i + len(run)].name == f"{g.group(1)}{len(run) + 1}":
                run.append(i + len(run))
        if len(run) >= 2:
            out.append((g.group(1), run, s))
        else:
            out.append((s.name, [i], s))
        i += len(run)
    return out


def c_comment(text):
    return (text or "").replace("*/", "* /").replace("\n", " ")


def enum_name(text):
    name = re.sub(r"[^0-9A-Za-z]+", "_", str(text)).strip("_").upper()
    if not name or name[0].isdigit():
        raise ValueError(f"value table entry '{text}' is not usable as a C name")
    return name


def _message_header(index, m):
    """The header's lines of message m: its id, struct, pack / clip / read and its value tables' enums."""
    h = []
    snake = camel_to_snake_case(m.name)
    t = f"vi_{snake}_msg"
    upper = snake.upper()
    h.append(f"/* {m.name} (0x{m.frame_id:03x}, {m.length} bytes): {c_comment(m.comment)} */")
    h.append(f"enum {{ VI_MSG_{upper} = {index}, VI_{upper}_ID = 0x{m.frame_id:03x} }};")
    h.append(f"typedef struct {t} {{")
    for field, idx, s in fields(m):
        unit = f" [{s.unit}]" if s.unit else ""
        dims = f"[{len(idx)}]" if len(idx) > 1 else ""
        text = c_comment(s.comment) if len(idx) == 1 else re.sub(r"\b1\b", "i", c_comment(s.comment), count=1)
        h.append(f"    double {field}{dims};{' ' * max(1, 24 - len(field) - len(dims))}/*{unit} {text} */")
    h.append(f"}} {t};")
    h.append("/* Seals m into a frame with this counter: VI_OK, VI_E_NONFINITE or VI_E_RANGE (frame_codec.h). */")
    h.append(f"int vi_{snake}_pack(const {t} *m, uint8_t counter, vi_can_frame *out);")
    h.append("/* Every field clipped into its DBC range (a NaN to the range's lower end), so a value beyond it is")
    h.append(" * still sent, saturated. */")
    h.append(f"void vi_{snake}_clip({t} *m);")
    h.append("/* The fields from phys[], the values vi_frame_accept returned for this message. */")
    h.append(f"void vi_{snake}_read(const double *phys, {t} *m);")
    for s in m.signals:
        if s.choices:
            h.append(f"enum vi_{snake}_{camel_to_snake_case(s.name)} {{")
            for value, label in s.choices.items():
                h.append(f"    VI_{upper}_{camel_to_snake_case(s.name).upper()}_{enum_name(label)} = {int(value)},")
            h.append("};")
    h.append("")
    return h


def _message_source(m):
    """The source's lines of message m: pack, clip and read."""
    snake = camel_to_snake_case(m.name)
    t = f"vi_{snake}_msg"
    upper = snake.upper()
    c = []
    n = len(m.signals)
    c.append(f"int vi_{snake}_pack(const {t} *m, uint8_t counter, vi_can_frame *out)\n{{")
    c.append(f"    double phys[{n}] = {{0}};")
    for field, idx, _ in fields(m):
        for k, i in enumerate(idx):
            c.append(f"    phys[{i}] = m->{field}{f'[{k}]' if len(idx) > 1 else ''};")
    c.append(f"    return vi_frame_pack(&vi_dbc_messages[VI_MSG_{upper}], phys, counter, out);\n}}\n")
    c.append(f"void vi_{snake}_clip({t} *m)\n{{")
    for field, idx, _ in fields(m):
        for k, i in enumerate(idx):
            sig = m.signals[i]
            ref = f"m->{field}{f'[{k}]' if len(idx) > 1 else ''}"
            lo = sig.minimum if sig.minimum is not None else raw_min(sig) * sig.scale + sig.offset
            hi = sig.maximum if sig.maximum is not None else raw_max(sig) * sig.scale + sig.offset
            c.append(f"    {ref} = fmin(fmax({ref}, {float(lo)!r}), {float(hi)!r});")
    c.append("}\n")
    c.append(f"void vi_{snake}_read(const double *phys, {t} *m)\n{{")
    for field, idx, _ in fields(m):
        for k, i in enumerate(idx):
            c.append(f"    m->{field}{f'[{k}]' if len(idx) > 1 else ''} = phys[{i}];")
    c.append("}\n")
    return c


def generate(dbc_path):
    db = cantools.database.load_file(str(dbc_path))
    name = pathlib.Path(dbc_path).name
    h = [
        f"/* Generated from {name} by tools/varimp_tools/dbc_frames.py. Do not edit. */",
        "#ifndef VI_VARIMP_FRAMES_H",
        "#define VI_VARIMP_FRAMES_H",
        "",
        "#include <stdint.h>",
        "",
        '#include "io/can_frame.h"',
        '#include "protocol/dbc_table.h"',
        "",
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        "",
        f"#define VI_DBC_MESSAGE_COUNT {len(db.messages)}",
        "",
    ]
    c = [
        f"/* Generated from {name} by tools/varimp_tools/dbc_frames.py. Do not edit. */",
        '#include "protocol/varimp_frames.h"',
        "",
        "#include <math.h>",
        "",
        '#include "protocol/frame_codec.h"',
        "",
        "_Static_assert(VI_DBC_MESSAGE_COUNT <= VI_FRAME_MAX_MESSAGES, "
        '"more DBC messages than frame_codec has counter guards");',
        "",
    ]
    for index, m in enumerate(db.messages):
        h += _message_header(index, m)
        c += _message_source(m)
    h += ["#ifdef __cplusplus", "}", "#endif", "#endif"]
    return "\n".join(h) + "\n", "\n".join(c)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_version(ap)
    ap.add_argument("dbc", help="the DBC file (firmware/protocol/varimp.dbc)")
    ap.add_argument("header", help="the C header to write (protocol/varimp_frames.h)")
    ap.add_argument("source", help="the C file to write")
    a = ap.parse_args(argv)
    try:
        header, source = generate(a.dbc)
    except (OSError, ValueError, cantools.database.UnsupportedDatabaseFormatError) as e:
        print(f"dbc_frames: cannot read {a.dbc}: {e}", file=sys.stderr)
        return 1
    atomic.write_text(a.header, header)
    atomic.write_text(a.source, source)
    return 0


if __name__ == "__main__":
    sys.exit(main())
