"""The arms' joint count, control period and limits, declared once (declared/panda.toml, the Franka Emika Panda
the plant simulates; declared/fr3.toml, the Franka Research 3 a controller or varimp-franka may drive), for the
tools; the build generates the firmware's header from the same files:

    python -m varimp_tools.panda header.h   (the build step; never edit the output)
"""

import argparse
import pathlib
import tomllib

import numpy as np

from varimp_tools import atomic

DECLARED = pathlib.Path(__file__).with_name("declared")
DECLARATION = DECLARED / "panda.toml"
ARM_NAMES = ("panda", "fr3")  # the order of the firmware's VI_ARM_* codes
ARRAYS = ("q_min_rad", "q_max_rad", "dq_max_rad_s", "tau_max_Nm")
SCALARS = ("control_period_s", "tau_rate_max_Nm_s", "q_margin_rad", "dq_margin_factor")


def _load(path):
    """One arm's declaration, checked: ValueError naming the file and the key."""
    d = tomllib.loads(path.read_text())
    for k in (*ARRAYS, *SCALARS, "dof"):
        if k not in d:
            raise ValueError(f"{path}: no {k}")
    for k in ARRAYS:
        if len(d[k]) != int(d["dof"]):
            raise ValueError(f"{path}: {k} has {len(d[k])} entries, dof is {d['dof']}")
    if not np.all(np.array(d["q_min_rad"]) < np.array(d["q_max_rad"])):
        raise ValueError(f"{path}: q_min_rad must lie below q_max_rad for every joint")
    for k in SCALARS:
        if not float(d[k]) > 0:
            raise ValueError(f"{path}: {k} must be positive")
    return {k: (np.array(v, dtype=float) if k in ARRAYS else v) for k, v in d.items()}


ARMS = {name: _load(DECLARED / f"{name}.toml") for name in ARM_NAMES}
_D = ARMS["panda"]
if any(ARMS[a]["dof"] != _D["dof"] or ARMS[a]["control_period_s"] != _D["control_period_s"] for a in ARMS):
    raise ValueError(f"{DECLARED}: every arm needs the Panda's dof and control period (one controller, one bus)")

DOF = int(_D["dof"])
CONTROL_PERIOD_S = float(_D["control_period_s"])
Q_MIN_RAD, Q_MAX_RAD, DQ_MAX_RAD_S, TAU_MAX_NM = (_D[k] for k in ARRAYS)
TAU_RATE_MAX_NM_S = float(_D["tau_rate_max_Nm_s"])
Q_MARGIN_RAD = float(_D["q_margin_rad"])
DQ_MARGIN_FACTOR = float(_D["dq_margin_factor"])


def _c_number(x):
    return repr(float(x))


def _c_array(x):
    return "{" + ", ".join(_c_number(v) for v in x) + "}"


def generate_c():
    lines = [
        "/* Generated from tools/varimp_tools/declared/panda.toml and fr3.toml by varimp_tools.panda. Do not edit. */",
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
        lines.append(f"#define VI_PANDA_{k.upper()}_INIT {_c_array(_D[k])}  /* [{units[k]}] */")
    codes = ", ".join(f"VI_ARM_{name.upper()} = {i}" for i, name in enumerate(ARM_NAMES))
    lines += [
        "",
        "/* the arms a controller can be told it drives (controller.arm), in the order of ARM_NAMES; each row of",
        " * VI_ARM_LIMITS_INIT: q_min, q_max [rad], dq_max [rad/s], tau_max [Nm], tau rate [Nm/s], q margin [rad],",
        " * dq margin factor (robot/panda_limits.h's vi_arm_limits) */",
        f"enum {{ {codes}, VI_ARM_COUNT = {len(ARM_NAMES)} }};",
        "#define VI_ARM_LIMITS_INIT \\",
        "    { \\",
    ]
    for name in ARM_NAMES:
        a = ARMS[name]
        row = ", ".join([*(_c_array(a[k]) for k in ARRAYS), *(_c_number(a[k]) for k in SCALARS[1:])])
        lines.append(f"        {{{row}}}, /* {name} */ \\")
    lines += ["    }", "", "#endif", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Generate the firmware's arms header from declared/panda.toml and fr3.toml (build step)"
    )
    ap.add_argument("header")
    a = ap.parse_args(argv)
    atomic.write_text(a.header, generate_c())


if __name__ == "__main__":
    main()
