"""The Panda's joint count, control period and limits, declared once (declared/panda.toml), for the tools;
the build generates the firmware's header from the same file:

    python -m varimp_tools.panda header.h   (the build step; never edit the output)
"""

import argparse
import pathlib
import tomllib

import numpy as np

from varimp_tools import atomic

DECLARATION = pathlib.Path(__file__).with_name("declared") / "panda.toml"
_D = tomllib.loads(DECLARATION.read_text())
ARRAYS = ("q_min_rad", "q_max_rad", "dq_max_rad_s", "tau_max_Nm")
SCALARS = ("control_period_s", "tau_rate_max_Nm_s", "q_margin_rad", "dq_margin_factor")

DOF = int(_D["dof"])
CONTROL_PERIOD_S = float(_D["control_period_s"])
Q_MIN_RAD, Q_MAX_RAD, DQ_MAX_RAD_S, TAU_MAX_NM = (np.array(_D[k], dtype=float) for k in ARRAYS)
TAU_RATE_MAX_NM_S = float(_D["tau_rate_max_Nm_s"])
Q_MARGIN_RAD = float(_D["q_margin_rad"])
DQ_MARGIN_FACTOR = float(_D["dq_margin_factor"])


def _check():
    for k in ARRAYS:
        if len(_D[k]) != DOF:
            raise ValueError(f"{DECLARATION}: {k} has {len(_D[k])} entries, dof is {DOF}")
    if not np.all(Q_MIN_RAD < Q_MAX_RAD):
        raise ValueError(f"{DECLARATION}: q_min_rad must lie below q_max_rad for every joint")
    for k in SCALARS:
        if not float(_D[k]) > 0:
            raise ValueError(f"{DECLARATION}: {k} must be positive")


_check()


def _c_number(x):
    return repr(float(x))


def generate_c():
    lines = [
        "/* Generated from tools/varimp_tools/declared/panda.toml by varimp_tools.panda. Do not edit. */",
        "#ifndef VI_PANDA_DECLARED_H",
        "#define VI_PANDA_DECLARED_H",
        "",
        f"enum {{ VI_PANDA_DOF = {DOF} }};  /* joints */",
        f"#define VI_CONTROL_PERIOD_S {_c_number(CONTROL_PERIOD_S)}  /* one controller step, one plant step [s] */",
        f"#define VI_PANDA_TAU_RATE_MAX_NM_S {_c_number(TAU_RATE_MAX_NM_S)}  /* |d tau / dt| limit [Nm/s] */",
        f"#define VI_PANDA_Q_MARGIN_RAD {_c_number(Q_MARGIN_RAD)}  /* plausibility margin beyond the stops [rad] */",
        f"#define VI_PANDA_DQ_MARGIN_FACTOR {_c_number(DQ_MARGIN_FACTOR)}  /* plausible |dq| up to this x the rated "
        f"speed */",
        "",
        "/* per-joint initialisers: `const double x[VI_PANDA_DOF] = VI_PANDA_..._INIT;` */",
    ]
    units = {"q_min_rad": "rad", "q_max_rad": "rad", "dq_max_rad_s": "rad/s", "tau_max_Nm": "Nm"}
    for k in ARRAYS:
        values = ", ".join(_c_number(x) for x in _D[k])
        lines.append(f"#define VI_PANDA_{k.upper()}_INIT {{{values}}}  /* [{units[k]}] */")
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Generate the firmware's Panda header from declared/panda.toml (build step)"
    )
    ap.add_argument("header")
    a = ap.parse_args(argv)
    atomic.write_text(a.header, generate_c())


if __name__ == "__main__":
    main()
