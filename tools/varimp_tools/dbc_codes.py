"""Generate the firmware's codes from the DBC's value tables (build step; never edit the output by hand).

The fault and status bits, the joint limit a state broke, the door's phases, the controller's modes and the
plant's states and faults are declared once, as the value tables (VAL_) of varimp.dbc: this writes them as
plain C enums (no frame types, so the Cortex-M7 core can include it) and the Python tools read the same tables
(varimp_tools.protocol.values). A table's NONE entry names "no bit": it is left out of bit-field enums.
"""

import argparse
import pathlib

import cantools

from varimp_tools import add_version, atomic
from varimp_tools.dbc_frames import enum_name

# (message, signal, C enum, prefix, offset, what it is): the code's value is the table's value + offset
CODES = (
    (
        "CtrlStatus",
        "Faults",
        "vi_fault",
        "VI_FAULT_",
        0,
        "the controller's latched faults: set once, the command ramps to the safe torque and stays there until a "
        "restart (telemetry fault_bits, CtrlStatus.Faults)",
    ),
    (
        "CtrlStatus",
        "Status",
        "vi_status",
        "VI_STATUS_",
        0,
        "per-step status: true of this step only, the arm stays under control (telemetry status_bits)",
    ),
    (
        "CtrlStatus",
        "BadLimit",
        "vi_limit",
        "VI_LIMIT_",
        0,
        "which check of the arm's limits a joint state failed (telemetry bad_limit, CtrlStatus.BadLimit)",
    ),
    (
        "CtrlStatus",
        "State",
        "vi_door_phase",
        "VI_DOOR_",
        -1,
        "the door task's phases: CtrlStatus.State is the phase + 1 (0: no door task)",
    ),
    ("CtrlStatus", "Mode", "vi_ctrl_mode_code", "VI_MODE_", 0, "controller.mode as CtrlStatus.Mode sends it"),
    ("PlantStatus", "State", "vi_plant_state", "VI_PLANT_STATE_", 0, "the plant's state (PlantStatus.State)"),
    (
        "PlantStatus",
        "Faults",
        "vi_plant_fault",
        "VI_PLANT_FAULT_",
        0,
        "the plant's latched faults (PlantStatus.Faults; an E-stop release clears them)",
    ),
)


def is_bits(table):
    """A bit field: every entry but NONE a single bit."""
    return all(v == 0 and n == "NONE" or v and not v & (v - 1) for v, n in table) and any(v > 1 for v, _ in table)


def generate(dbc_path):
    db = cantools.database.load_file(str(dbc_path))
    name = pathlib.Path(dbc_path).name
    out = [
        f"/* Generated from {name}'s value tables by tools/varimp_tools/dbc_codes.py. Do not edit. */",
        "#ifndef VI_VARIMP_CODES_H",
        "#define VI_VARIMP_CODES_H",
        "",
    ]
    for message, signal, enum, prefix, offset, what in CODES:
        choices = db.get_message_by_name(message).get_signal_by_name(signal).choices
        if not choices:
            raise ValueError(f"{name}: {message}.{signal} has no value table (VAL_) for {enum}")
        table = sorted((int(v), str(n)) for v, n in choices.items())
        bits = is_bits(table)
        entries = [(prefix + enum_name(n), v + offset) for v, n in table if not (n == "NONE" and (bits or offset))]
        width = max(len(e) for e, _ in entries)
        out.append(f"/* {message}.{signal}: {what} */")
        out.append(f"typedef enum {enum} {{")
        for i, (e, v) in enumerate(entries):
            value = f"1u << {v.bit_length() - 1}" if bits else str(v)
            out.append(f"    {e}{' ' * (width - len(e))} = {value}{',' if i + 1 < len(entries) else ''}")
        out.append(f"}} {enum};")
        out.append("")
    out += ["#endif", ""]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_version(ap)
    ap.add_argument("dbc", help="varimp.dbc")
    ap.add_argument("header", help="the C header to write (protocol/varimp_codes.h)")
    a = ap.parse_args(argv)
    atomic.write_text(a.header, generate(a.dbc))


if __name__ == "__main__":
    main()
