"""The controller's configuration keys (varimp_ctrl --config) and the plant's scene keys (varimp_plant --scene),
each declared once: declared/ctrl_config.toml and declared/scene.toml hold every key's table, name, the C++
field it sets, type, default, range or choices, array length, unit and help. The build generates from them the
key table the programs read their files with (gen/app/ctrl_config_keys.hpp, gen/sim/scene_keys.hpp: the
defaults every config and scene starts from, --config-help and --scene-help); the tools read the same defaults
and check the files they write against the same ranges here.

    python -m varimp_tools.config_keys ctrl_config|scene OUT.hpp   (the build step; never edit the output)
"""

import argparse
import math
import pathlib
import tomllib

import tomli_w

from varimp_tools import atomic

DECLARED = pathlib.Path(__file__).with_name("declared")
TYPES = ("real", "integer", "boolean", "choice", "text")
PYTHON_TYPE = {"real": (int, float), "integer": (int,), "boolean": (bool,), "choice": (str,), "text": (str,)}


class DeclarationError(ValueError):
    """A malformed declaration, naming the file and the key."""


def _check_key(where, k):
    for field in ("table", "name", "field", "type", "default", "help"):
        if field not in k:
            raise DeclarationError(f"{where}: no {field}")
    if k["type"] not in TYPES:
        raise DeclarationError(f"{where}: type must be one of {', '.join(TYPES)}")
    if k["type"] in ("real", "integer"):
        if not all(isinstance(k.get(b), (int, float)) and math.isfinite(k[b]) for b in ("min", "max")):
            raise DeclarationError(f"{where}: a {k['type']} key needs finite min and max")
        if not k["min"] <= k["max"]:
            raise DeclarationError(f"{where}: min above max")
    if k["type"] == "choice" and not (isinstance(k.get("choices"), dict) and k["choices"]):
        raise DeclarationError(f'{where}: a choice key needs choices = {{name = "C value", ...}}')
    n = k.get("n", 1)
    if not (isinstance(n, int) and 1 <= n <= 64) or (n > 1 and k["type"] != "real"):
        raise DeclarationError(f"{where}: n (1..64) is for real keys only")
    problem = None if k["type"] == "text" and k["default"] == "" else value_problem(k, k["default"])
    if problem:  # an empty text default: none (a file cannot give an empty one)
        raise DeclarationError(f"{where}: default {problem}")


def keys(which):
    """The declared keys of 'ctrl_config' or 'scene' in file order; DeclarationError naming file and table.key."""
    path = DECLARED / f"{which}.toml"
    try:
        doc = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise DeclarationError(f"{path}: {e}") from e
    out, seen = doc.get("key", []), set()
    for i, k in enumerate(out):
        where = f"{path}: key {i + 1} ({k.get('table', '?')}.{k.get('name', '?')})"
        _check_key(where, k)
        if (k["table"], k["name"]) in seen:
            raise DeclarationError(f"{where}: declared twice")
        seen.add((k["table"], k["name"]))
    return out


def declaration(which):
    """The declaration's header entries (root struct, its header, the generated function's name)."""
    doc = tomllib.loads((DECLARED / f"{which}.toml").read_text())
    return {name: doc[name] for name in ("root", "header", "function")}


def value_problem(k, v):
    """Why v is not a valid value of key k (as a TOML file would hold it), or None."""
    n = k.get("n", 1)
    if k["type"] == "real" and n > 1 and not k.get("each"):
        if not isinstance(v, list) or len(v) != n:
            return f"must be an array of {n} numbers"
        return next((f"[{i}]: {p}" for i, x in enumerate(v) if (p := value_problem({**k, "n": 1}, x))), None)
    if isinstance(v, bool) and k["type"] != "boolean" or not isinstance(v, PYTHON_TYPE[k["type"]]):
        return f"must be a {k['type']}"
    if k["type"] in ("real", "integer") and not (math.isfinite(v) and k["min"] <= v <= k["max"]):
        return f"{v} is outside [{k['min']}, {k['max']}]{' ' + k['unit'] if k.get('unit') else ''}"
    if k["type"] == "choice" and v not in k["choices"]:
        return f"must be one of {'|'.join(k['choices'])}"
    if k["type"] == "text" and not v:
        return "must be a non-empty string"
    return None


def defaults(which):
    """{table: {name: default}} as a file of this kind would spell them."""
    out = {}
    for k in keys(which):
        out.setdefault(k["table"], {})[k["name"]] = k["default"]
    return out


def default(which, table, name):
    """One key's declared default; KeyError naming the key when it is not declared."""
    try:
        return defaults(which)[table][name]
    except KeyError:
        raise KeyError(f"{which}: {table}.{name} is not a declared key") from None


def check(which, doc, where):
    """A parsed file of this kind ({table: {key: value}}, sub-tables nested) against the declaration: ValueError
    naming where and table.key for an unknown table or key and for a value of the wrong type or out of range."""
    declared = {(k["table"], k["name"]): k for k in keys(which)}
    tables = {t for t, _ in declared}

    def walk(table, prefix):
        for name, v in table.items():
            full = f"{prefix}.{name}" if prefix else name
            if isinstance(v, dict):
                if full not in tables:
                    raise ValueError(f"{where}: unknown table [{full}]")
                walk(v, full)
            elif (prefix, name) not in declared:
                raise ValueError(f"{where}: unknown key {full}")
            elif problem := value_problem(declared[(prefix, name)], v):
                raise ValueError(f"{where}: {full}: {problem}")

    walk(doc, "")


def write(which, path, doc):
    """doc as a TOML file of this kind at path, checked first: ValueError naming the path and table.key, and
    nothing written, when the declaration refuses it."""
    check(which, doc, str(path))
    atomic.write_text(path, tomli_w.dumps(doc))


def _c_string(text):
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_number(x):
    return repr(float(x))


def _c_key(k, root):
    """One key's constructor call in the generated table."""
    t, n, field = k["type"], k.get("n", 1), f"{root}.{k['field']}"
    head = f"{_c_string(k['table'])}, {_c_string(k['name'])}"
    if t == "real":
        d = k["default"] if isinstance(k["default"], list) else [k["default"]]
        target = field if n > 1 else f"&{field}"
        if k.get("each"):
            ctor, default_text = "real_each", _c_number(d[0])
        else:
            ctor, default_text = "real", "{" + ", ".join(map(_c_number, d)) + "}"
        call = (
            f"{ctor}({head}, {target}, {n}, {default_text}, {_c_number(k['min'])}, {_c_number(k['max'])}, "
            f"{_c_string(k.get('unit', ''))}, {_c_string(k['help'])})"
        )
    elif t == "integer":
        call = (
            f"integer({head}, &{field}, {int(k['default'])}L, {_c_number(k['min'])}, {_c_number(k['max'])}, "
            f"{_c_string(k['help'])})"
        )
    elif t == "choice":
        values = ", ".join(f"{{{_c_string(name)}, {value}}}" for name, value in k["choices"].items())
        call = (
            f"choice({head}, &{field}, {_c_string(k['default'])}, {_c_string('|'.join(k['choices']))}, {{{values}}}, "
            f"{_c_string(k['help'])})"
        )
    elif t == "boolean":
        call = f"boolean({head}, &{field}, {'true' if k['default'] else 'false'}, {_c_string(k['help'])})"
    else:
        call = f"text({head}, &{field}, {_c_string(k['default'])}, {_c_string(k['help'])})"
    if "given" in k:
        call = f"given_by({call}, &{root}.{k['given']})"
    return f"    k.push_back({call});"


def _c_shape(k, root):
    """A compile-time check the constructors cannot make: a real key's array length, an integer key's integral
    field (a double would take the value silently). None for the others (their constructors check the type)."""
    field, where = f"{root}.{k['field']}", f"{k['table']}.{k['name']}"
    if k["type"] == "real":
        n = k.get("n", 1)
        return f'    static_assert(sizeof({field}) == {n} * sizeof(double), "{where}: {n} double(s)");'
    if k["type"] == "integer":
        kind = f"decltype({field})"
        test = f"std::is_integral<{kind}>::value || std::is_enum<{kind}>::value"
        return f'    static_assert({test}, "{where}: integral");'
    return None


def generate_cpp(which):
    """The generated header: the function that lists every declared key bound to its field."""
    ks, head = keys(which), declaration(which)
    root, var = head["root"], "x"
    lines = [
        f"// Generated from tools/varimp_tools/declared/{which}.toml by varimp_tools.config_keys. Do not edit.",
        "#pragma once",
        "",
        "#include <string>",
        "#include <type_traits>",
        "#include <vector>",
        "",
        f'#include "{head["header"]}"',
        '#include "common/toml_keys.hpp"',
        "",
        "namespace varimp {",
        "",
        f"// Every key of {which}.toml bound to its field of {var}, with its default, range, unit and help.",
        f"inline std::vector<Key> {head['function']}({root} &{var})",
        "{",
    ]
    lines += [line for line in (_c_shape(k, var) for k in ks) if line]
    lines += ["    std::vector<Key> k;", f"    k.reserve({len(ks)});"]
    lines += [_c_key(k, var) for k in ks]
    lines += ["    return k;", "}", "", "}  // namespace varimp", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("which", choices=("ctrl_config", "scene"), help="the declaration")
    ap.add_argument("header", type=pathlib.Path, help="the generated C++ header to write")
    args = ap.parse_args(argv)
    try:
        text = generate_cpp(args.which)
    except DeclarationError as e:
        raise SystemExit(f"config_keys: {e}")
    atomic.write_text(args.header, text)


if __name__ == "__main__":
    main()
