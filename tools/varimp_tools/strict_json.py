"""JSON as RFC 8259 writes it, for every report and summary the tools emit: a non-finite number (a metric
with no value, e.g. the change of K over an empty window) becomes null, since NaN and Infinity are not JSON
and jq, JavaScript and Foxglove refuse them. numpy scalars and arrays are written as the numbers they hold.
A reader sees null where the value is missing; text stays escaped by json itself."""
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
