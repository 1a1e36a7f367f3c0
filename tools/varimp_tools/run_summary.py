"""The run summaries of varimp_ctrl and varimp_plant, declared once (declared/run_summary.toml): the build
generates the programs' C struct and writer from the declaration, and the tools read a summary through it here,
so a key the programs stop printing, or print with another type, is an error naming the program and the key
instead of a default that hides it.

    python -m varimp_tools.run_summary header.h source.c   (the build step; never edit the output)
"""

import argparse
import json
import pathlib
import tomllib

from varimp_tools import atomic

DECLARATION = pathlib.Path(__file__).with_name("declared") / "run_summary.toml"
PROGRAMS = {"ctrl": "varimp_ctrl", "plant": "varimp_plant"}


def fields(program):
    """The declared fields of "ctrl" or "plant", in print order."""
    return tomllib.loads(DECLARATION.read_text())[program]


def _checked(program, key, f, v):
    where = f"{PROGRAMS[program]} summary: '{key}'"
    t = f["type"]
    if t == "int" and not (isinstance(v, int) and not isinstance(v, bool)):
        raise ValueError(f"{where} is {v!r}, not an integer")
    if t == "number" and not (v is None or isinstance(v, (int, float)) and not isinstance(v, bool)):
        raise ValueError(f"{where} is {v!r}, not a number or null")
    if t == "string" and not isinstance(v, str):
        raise ValueError(f"{where} is {v!r}, not a string")
    if t == "numbers" and not (isinstance(v, list) and len(v) == f["n"]):
        raise ValueError(f"{where} is {v!r}, not {f['n']} numbers")
    if t == "phases" and not (isinstance(v, dict) and list(v) == f["phases"]):
        raise ValueError(f"{where} names the phases {list(v) if isinstance(v, dict) else v!r}, not {f['phases']}")
    return float(v) if t == "number" and v is not None else v


def parse(program, line):
    """The summary line of program ("ctrl" or "plant") as a dict, every declared key checked (optional ones
    may be absent); ValueError naming the program and the key otherwise."""
    try:
        obj = json.loads(line)
    except json.JSONDecodeError as e:
        raise ValueError(f"{PROGRAMS[program]} summary is not JSON ({e}): {line[:200]!r}") from None
    declared = {f["name"]: f for f in fields(program)}
    unknown = sorted(set(obj) - set(declared))
    if unknown:
        raise ValueError(f"{PROGRAMS[program]} summary: undeclared keys {unknown} (declared/run_summary.toml)")
    out = {}
    for key, f in declared.items():
        if key not in obj:
            if not f.get("optional"):
                raise ValueError(f"{PROGRAMS[program]} summary: '{key}' is missing")
            continue
        out[key] = _checked(program, key, f, obj[key])
    return out


def from_stdout(program, text):
    """The summary in a program's stdout: its last line."""
    lines = text.strip().splitlines()
    if not lines:
        raise ValueError(f"{PROGRAMS[program]} printed no summary")
    return parse(program, lines[-1])


# ---- the C side (build step) ----

C_TYPES = {"int": "long long", "number": "double", "string": "const char *"}


def _struct(program):
    name = f"vi_{program}_summary"
    lines = [f"typedef struct {name} {{"]
    for f in fields(program):
        unit = f" [{f['unit']}]" if f.get("unit") else ""
        doc = f"/* {f['help']}{unit} */"
        if f.get("optional"):
            lines.append(f"    int has_{f['name']};")
        if f["type"] in C_TYPES:
            lines.append(f"    {C_TYPES[f['type']]}{'' if f['type'] == 'string' else ' '}{f['name']};  {doc}")
        else:
            n = len(f["phases"]) if f["type"] == "phases" else f["n"]
            lines.append(f"    double {f['name']}[{n}];  {doc}")
    lines.append(f"}} {name};")
    for f in fields(program):
        if f["type"] == "phases":
            prefix = f"VI_{program.upper()}_PHASE_"
            lines.append(
                "enum { "
                + ", ".join(f"{prefix}{p.upper()}" for p in f["phases"])
                + f", {prefix}COUNT }};  /* {f['name']}'s indices */"
            )
    lines.append("/* One JSON line on out: the fields in declaration order, a non-finite number as null. */")
    lines.append(f"void {name}_write(FILE *out, const {name} *s);")
    return lines


def _writer(program):
    name = f"vi_{program}_summary"
    body = [
        f"void {name}_write(FILE *out, const {name} *s)",
        "{",
        "    char b[64];",
        '    const char *sep = "";',
        '    fputs("{", out);',
    ]
    for f in fields(program):
        key, t = f["name"], f["type"]
        ind = "    "
        if f.get("optional"):
            body.append(f"    if (s->has_{key}) {{")
            ind = "        "
        head = f'{ind}fprintf(out, "%s\\"{key}\\": ", sep);'
        body.append(head)
        if t == "int":
            body.append(f'{ind}fprintf(out, "%lld", s->{key});')
        elif t == "number":
            body.append(f"{ind}fputs(vi_json_number(b, s->{key}, {f['decimals']}), out);")
        elif t == "string":
            body.append(f'{ind}fprintf(out, "\\"%s\\"", vi_json_escape(b, sizeof b, s->{key} ? s->{key} : ""));')
        elif t == "numbers":
            body.append(f"{ind}for (int i = 0; i < {f['n']}; ++i) {{")
            body.append(f'{ind}    if (isfinite(s->{key}[i])) fprintf(out, "%s%.6g", i ? ", " : "[", s->{key}[i]);')
            body.append(f'{ind}    else fprintf(out, "%snull", i ? ", " : "[");')
            body.append(f"{ind}}}")
            body.append(f'{ind}fputs("]", out);')
        elif t == "phases":
            for i, p in enumerate(f["phases"]):
                body.append(
                    f'{ind}fprintf(out, "%s\\"{p}\\": %s", "{"{" if i == 0 else ", "}", '
                    f"vi_json_number(b, s->{key}[{i}], {f['decimals']}));"
                )
            body.append(f'{ind}fputs("}}", out);')
        else:
            raise ValueError(f"{DECLARATION}: {program}.{key}: unknown type '{t}'")
        body.append(f'{ind}sep = ", ";')
        if f.get("optional"):
            body.append("    }")
    body += ['    fputs("}\\n", out);', "}"]
    return body


def generate_c():
    head = [
        "/* Generated from tools/varimp_tools/declared/run_summary.toml by varimp_tools.run_summary. Do not edit. */",
        "#ifndef VI_RUN_SUMMARY_H",
        "#define VI_RUN_SUMMARY_H",
        "",
        "#include <stdio.h>",
        "",
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        "",
    ]
    for program in PROGRAMS:
        head += [f"/* {PROGRAMS[program]}'s run summary */"] + _struct(program) + [""]
    head += ["#ifdef __cplusplus", "}", "#endif", "#endif", ""]
    src = [
        "/* Generated from tools/varimp_tools/declared/run_summary.toml by varimp_tools.run_summary. Do not edit. */",
        '#include "common/run_summary.h"',
        "",
        "#include <math.h>",
        "",
        '#include "common/vi_args.h"',
        "",
    ]
    for program in PROGRAMS:
        src += _writer(program) + [""]
    return "\n".join(head), "\n".join(src)


def main(argv=None):
    ap = argparse.ArgumentParser(description="Generate the programs' run-summary struct and writer (build step)")
    ap.add_argument("header")
    ap.add_argument("source")
    a = ap.parse_args(argv)
    header, source = generate_c()
    atomic.write_text(a.header, header)
    atomic.write_text(a.source, source)


if __name__ == "__main__":
    main()
