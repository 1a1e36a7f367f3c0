"""One reader for the LCM logs of a run (varimp_tools.logged_run, lcm-logger): telemetry and ground truth as
numpy arrays, one row per message, and the telemetry aligned to the ground-truth step it answered. Used by
both papers' experiment runners and by varimp-view.

The reader parses LCM's log format itself (each event: sync word 0xEDA1DA01, event number, timestamp [us],
channel and data lengths, channel, data) and reads the messages of a channel as one numpy structured array
built from the lcm-gen type's own field list (__slots__, __typenames__, __dimensions__: LCM encodes
fixed-size fields big-endian in that order after an 8-byte fingerprint), so a run of 8000 steps is read in
milliseconds instead of seconds of per-message decode. The fingerprint of every message is checked against
the type's; tests/py/test_run_log.py holds the result to lcm-gen's own decode field by field."""

import mmap
import pathlib
import struct
from collections.abc import Mapping

import numpy as np

CHANNELS = {"telemetry": "VARIMP_TELEMETRY", "ground_truth": "VARIMP_GROUND_TRUTH"}
SYNC = 0xEDA1DA01
_HEADER = struct.Struct(">IqqII")  # sync, event number, timestamp [us], channel length, data length
_WIRE = {
    "double": ">f8",
    "float": ">f4",
    "int64_t": ">i8",
    "int32_t": ">i4",
    "int16_t": ">i2",
    "int8_t": "i1",
    "byte": "u1",
    "boolean": "i1",
}


class LogError(RuntimeError):
    pass


class Fields(Mapping):
    """Field name -> array, each made when it is first read (make(name)) and kept: a report reads a dozen of the
    ~40 fields of a message, and converting all of them from the log's big-endian records was half its time."""

    def __init__(self, names, make):
        self._names, self._make, self._made = tuple(names), make, {}

    def __getitem__(self, name):
        if name not in self._made:
            if name not in self._names:
                raise KeyError(name)
            self._made[name] = self._make(name)
        return self._made[name]

    def __iter__(self):
        return iter(self._names)

    def __len__(self):
        return len(self._names)

    def __contains__(self, name):
        return name in self._names

    def __repr__(self):
        return f"Fields({', '.join(self._names)})"


def select_rows(fields, index):
    """fields with every array cut to rows index (an index array or a boolean mask), each when first read."""
    return Fields(fields, lambda name: fields[name][index])


def wire_dtype(lcm_type):
    """The structured dtype of lcm_type's encoding (fingerprint first); fixed-size fields only."""
    fields = [("_fingerprint", ">u8")]
    for name, typename, dims in zip(lcm_type.__slots__, lcm_type.__typenames__, lcm_type.__dimensions__):
        if typename not in _WIRE or (dims and not all(isinstance(d, int) for d in dims)):
            raise TypeError(f"{lcm_type.__name__}.{name}: {typename}{dims or ''} is not a fixed-size primitive field")
        fields.append((name, _WIRE[typename], tuple(dims or ())))
    return np.dtype(fields)


def _mapped(path):
    """The file's bytes, mapped from the page cache rather than copied out of it (read_bytes spent half a
    report's time copying; the arrays are views of these bytes). A log is read after its logger closed it:
    rewriting a log while it is read is no more supported here than with a copy."""
    with open(path, "rb") as f:
        try:
            return mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        except ValueError:  # an empty file cannot be mapped
            return b""


def index(path):
    """The whole events of the log file as arrays, and its bytes (mapped): (channels, channel [index into channels],
    data offset, data length, timestamp [us]) per event. An event cut off at the end of the file (a logger
    stopped mid-write) ends the log, as LCM's own reader does; a wrong sync word anywhere else is an error
    naming the byte offset. A log that one program wrote holds one channel in events of one size: those are
    read at once (the loop would cost a Python step per event); any other part event by event."""
    raw = _mapped(path)
    names, parts, at = [], [], 0
    fast = _uniform_prefix(raw)
    if fast is not None:
        name, n_events, stride, off, n_data, t_us = fast
        names.append(name)
        parts.append((np.zeros(n_events, np.int64), off, np.full(n_events, n_data, np.int64), t_us))
        at = n_events * stride
    rest = []
    while at + _HEADER.size <= len(raw):
        sync, _, t, n_channel, n_data = _HEADER.unpack_from(raw, at)
        if sync != SYNC:
            raise LogError(f"{path}: byte {at}: not an LCM log event (sync word 0x{sync:08X})")
        start = at + _HEADER.size
        if start + n_channel + n_data > len(raw):
            break
        name = raw[start : start + n_channel].decode("utf-8", "replace")
        if name not in names:
            names.append(name)
        rest.append((names.index(name), start + n_channel, n_data, t))
        at = start + n_channel + n_data
    if rest:
        parts.append(tuple(np.array(c, dtype=np.int64) for c in zip(*rest)))
    cols = [np.concatenate([part[i] for part in parts]) if parts else np.zeros(0, np.int64) for i in range(4)]
    return names, *cols, raw


def _uniform_prefix(raw):
    """The longest run of events from the start that repeat the first one's sync word, channel and lengths:
    (channel, events, bytes per event, data offsets, data length, timestamps [us]), or None."""
    if len(raw) < _HEADER.size:
        return None
    sync, _, _, n_channel, n_data = _HEADER.unpack_from(raw, 0)
    stride = _HEADER.size + n_channel + n_data
    n = len(raw) // stride
    if sync != SYNC or n == 0:
        return None
    ev = np.frombuffer(raw, dtype=np.uint8, count=n * stride).reshape(n, stride)
    same = np.r_[0:4, 20 : _HEADER.size + n_channel]  # all but the event number and the timestamp
    differ = np.flatnonzero((ev[:, same] != ev[0, same]).any(axis=1))
    n = int(differ[0]) if len(differ) else n
    if n == 0:
        return None
    t_us = ev[:n, 12:20].copy().view(">i8").ravel().astype(np.int64)
    name = raw[_HEADER.size : _HEADER.size + n_channel].decode("utf-8", "replace")
    return name, n, stride, np.arange(n, dtype=np.int64) * stride + _HEADER.size + n_channel, n_data, t_us


def events(path):
    """(channel, data offset, data length, timestamp [us]) of every whole event in the log file, and its
    bytes (index() as tuples)."""
    names, ch, off, n, t_us, raw = index(path)
    return [(names[c], int(o), int(k), int(t)) for c, o, k, t in zip(ch, off, n, t_us)], raw


def messages(path, channel, lcm_type, indexed=None):
    """Field name -> array over every message on channel in the log (vectors as rows), or None if none;
    integer fields as int64 and booleans as bool, as lcm-gen's decode followed by numpy.array gives them
    (a Fields: each converted when first read).
    indexed: index(path), when the caller reads several channels of one file."""
    names, ch, off, n, _, raw = indexed if indexed is not None else index(path)
    dtype = wire_dtype(lcm_type)
    if channel not in names:
        return None
    mine = ch == names.index(channel)
    off, n = off[mine], n[mine]
    sizes = set(np.unique(n).tolist())
    if sizes != {dtype.itemsize}:
        raise LogError(
            f"{path}: {channel}: messages of {sorted(sizes)} bytes, {lcm_type.__name__} encodes to "
            f"{dtype.itemsize}: a log written before the message type changed?"
        )
    step = np.diff(off)
    if len(step) and (step == step[0]).all() and step[0] >= dtype.itemsize:  # evenly spaced: a view of the file's bytes
        rec = np.ndarray((len(off),), dtype=dtype, buffer=raw, offset=int(off[0]), strides=(int(step[0]),))
    else:
        rec = np.frombuffer(b"".join(raw[o : o + k] for o, k in zip(off.tolist(), n.tolist())), dtype=dtype)
    fingerprint = struct.unpack(">Q", lcm_type._get_packed_fingerprint())[0]
    bad = np.flatnonzero(rec["_fingerprint"] != fingerprint)
    if len(bad):
        raise LogError(
            f"{path}: {channel} message {bad[0]}: fingerprint 0x{int(rec['_fingerprint'][bad[0]]):016X} is not "
            f"this build's {lcm_type.__name__} (0x{fingerprint:016X}): a log written before the type changed?"
        )
    boolean = {name for name, typename in zip(lcm_type.__slots__, lcm_type.__typenames__) if typename == "boolean"}

    def convert(name):
        v = rec[name]
        return v != 0 if name in boolean else v.astype(np.float64 if v.dtype.kind == "f" else np.int64)

    return Fields(lcm_type.__slots__, convert)


def types():
    from varimp import ground_truth_t, telemetry_t

    return {"telemetry": telemetry_t, "ground_truth": ground_truth_t}


def read_logs(paths):
    """{"telemetry": arrays or None, "ground_truth": arrays or None} from log files in any order (each file
    may hold either channel or both, as lcm-logger writes them)."""
    got = {"telemetry": None, "ground_truth": None}
    for p in paths:
        indexed = index(p)  # once a file, for both channels
        for key, t in types().items():
            part = messages(p, CHANNELS[key], t, indexed)
            if part is not None:
                got[key] = part if got[key] is None else {n: np.concatenate([got[key][n], part[n]]) for n in part}
    return got


def read_run(logs):
    """logs: {"telemetry": path, "ground_truth": path}. Returns (tm, gt, at): tm and gt are dicts of arrays over
    every telemetry / ground-truth message, at[i] the ground-truth row telemetry row i answered (-1: none)."""
    got = {}
    for key, t in types().items():
        path = pathlib.Path(logs[key])
        if not path.exists():
            raise LogError(f"{path}: missing")
        try:
            got[key] = messages(path, CHANNELS[key], t)
        except OSError as e:
            raise LogError(f"{path}: {e.strerror}") from None
        if got[key] is None:
            raise LogError(f"{path}: no {CHANNELS[key]} messages")
    tm, gt = got["telemetry"], got["ground_truth"]
    row = np.full(int(gt["step"].max()) + 1 if len(gt["step"]) else 1, -1, dtype=np.int64)
    row[gt["step"][gt["step"] >= 0]] = np.flatnonzero(gt["step"] >= 0)
    s = tm["plant_step"]
    at = np.where((s >= 0) & (s < len(row)), row[np.clip(s, 0, len(row) - 1)], -1)
    return tm, gt, at
