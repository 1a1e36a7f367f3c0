"""JSON as RFC 8259 writes it, for every report and summary the tools emit: a non-finite number (a metric
with no value, e.g. the change of K over an empty window) becomes null, since NaN and Infinity are not JSON
and jq, JavaScript and Foxglove refuse them. numpy scalars and arrays are written as the numbers they hold.
A reader sees null where the value is missing; text stays escaped by json itself.

    python -m varimp_tools.strict_json check DIR [DIR ...]   every *.json under the folders is strict JSON
                                                             (exit 1 naming each file that holds NaN or Infinity)"""

import json
import math

import numpy as np

from . import atomic


def plain(obj):
    """obj with non-finite floats as None and numpy values as Python ones (dicts, lists and tuples walked)."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def dumps(obj, indent=None):
    """Strict JSON text of obj (allow_nan=False after plain(): a stray NaN is a bug here, not output)."""
    return json.dumps(plain(obj), indent=indent, allow_nan=False)


def write(path, obj):
    """The report file, indented, whole or not at all (atomic)."""
    atomic.write_text(path, dumps(obj, indent=2) + "\n")


def _refuse_constant(name):
    raise ValueError(f"{name} is not JSON")


def problems(folders):
    """[(path, why)] of the *.json files under folders that are not strict JSON (NaN, Infinity, or no JSON)."""
    import pathlib

    out = []
    for folder in folders:
        for path in sorted(pathlib.Path(folder).rglob("*.json")):
            try:
                json.loads(path.read_text(), parse_constant=_refuse_constant)
            except (ValueError, UnicodeDecodeError) as e:
                out.append((path, str(e)))
    return out


def main(argv=None):
    import argparse
    import sys

    ap = argparse.ArgumentParser(description="Check that every JSON file under the folders is strict JSON")
    ap.add_argument("command", choices=["check"])
    ap.add_argument("folders", nargs="+")
    a = ap.parse_args(argv)
    bad = problems(a.folders)
    for path, why in bad:
        print(f"strict_json: {path}: {why}", file=sys.stderr)
    if not bad:
        print(f"strict_json: every JSON file under {', '.join(a.folders)} is strict")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
