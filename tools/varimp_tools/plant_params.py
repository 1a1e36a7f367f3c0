"""varimp_plant's own parameters (watchdog, lock-step waits, pace), declared once (declared/plant.toml): the
build generates the C struct, its defaults and the flag table from the declaration; the tools read the same
defaults and ranges here.

    python -m varimp_tools.plant_params header.h   (the build step; never edit the output)
"""

import argparse
import math
import pathlib
import tomllib

from varimp_tools import atomic

DECLARATION = pathlib.Path(__file__).with_name("declared") / "plant.toml"


def params():
    """The declared parameters in order, each {name, flag, default, min, max, unit, help}; ValueError naming the
    parameter when one is malformed."""
    out = tomllib.loads(DECLARATION.read_text())["param"]
    for p in out:
        for key in ("name", "flag", "default", "min", "max", "unit", "help"):
            if key not in p:
                raise ValueError(f"{DECLARATION}: parameter {p.get('name', '?')} has no {key}")
        if not all(math.isfinite(float(p[k])) for k in ("default", "min", "max")) or not p["min"] < p["max"]:
            raise ValueError(f"{DECLARATION}: {p['name']}: default, min and max must be finite, min below max")
        if ("unset" in p) == (p["min"] <= p["default"] <= p["max"]):
            raise ValueError(f"{DECLARATION}: {p['name']}: a default outside [min, max] needs unset, and only then")
    return out


DEFAULTS = {p["name"]: float(p["default"]) for p in params()}


def _c(x):
    return repr(float(x))


def _escape(text):
    return text.replace("\\", "\\\\").replace('"', '\\"')


def generate_c():
    ps = params()
    lines = [
        "/* Generated from tools/varimp_tools/declared/plant.toml by varimp_tools.plant_params. Do not edit. */",
        "#ifndef VI_PLANT_PARAMS_H",
        "#define VI_PLANT_PARAMS_H",
        "",
        "#include <stddef.h>",
        "",
        "/* varimp_plant's own parameters */",
        "typedef struct vi_plant_params {",
    ]
    lines += [f"    double {p['name']};  /* {p['help']} [{p['unit']}] */" for p in ps]
    lines += [
        "} vi_plant_params;",
        "",
        "#define VI_PLANT_PARAMS_DEFAULTS {" + ", ".join(_c(p["default"]) for p in ps) + "}",
        "",
        "/* one flag per parameter: --flag VALUE within [min, max] sets the field at offset */",
        "typedef struct vi_plant_param_info {",
        "    const char *name, *flag, *unit, *help;",
        "    const char *unset; /* what applies when the flag is not given (the default outside the range), or NULL */",
        "    double def, min, max;",
        "    size_t offset;",
        "} vi_plant_param_info;",
        "",
        f"enum {{ VI_PLANT_PARAM_COUNT = {len(ps)} }};",
        "static const vi_plant_param_info VI_PLANT_PARAM_INFO[VI_PLANT_PARAM_COUNT] = {",
    ]
    for p in ps:
        unset = f'"{_escape(p["unset"])}"' if "unset" in p else "NULL"
        lines.append(
            f'    {{"{p["name"]}", "{p["flag"]}", "{p["unit"]}", "{_escape(p["help"])}", {unset}, {_c(p["default"])}, '
            f"{_c(p['min'])}, {_c(p['max'])}, offsetof(vi_plant_params, {p['name']})}},"
        )
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description="Generate varimp_plant's parameter header from declared/plant.toml")
    ap.add_argument("header")
    a = ap.parse_args(argv)
    atomic.write_text(a.header, generate_c())


if __name__ == "__main__":
    main()
