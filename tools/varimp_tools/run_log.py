"""One reader for the LCM logs of a run (varimp_tools.logged_run, lcm-logger): telemetry and ground truth as
numpy arrays, one row per message, and the telemetry aligned to the ground-truth step it answered. Used by
both papers' experiment runners and by varimp-view.

The reader parses LCM's log format itself (each event: sync word 0xEDA1DA01, event number, timestamp [us],
channel and data lengths, channel, data) and reads the messages of a channel as one numpy structured array
built from the lcm-gen type's own field list (__slots__, __typenames__, __dimensions__: LCM encodes
fixed-size fields big-endian in that order after an 8-byte fingerprint), so a run of 8000 steps is read in
milliseconds instead of seconds of per-message decode. The fingerprint of every message is checked against
the type's; tests/py/test_run_log.py holds the result to lcm-gen's own decode field by field."""
import pathlib
import struct

import numpy as np

CHANNELS = {"telemetry": "VARIMP_TELEMETRY", "ground_truth": "VARIMP_GROUND_TRUTH"}
SYNC = 0xEDA1DA01
_HEADER = struct.Struct(">IqqII")  # sync, event number, timestamp [us], channel length, data length
_WIRE = {"double": ">f8", "float": ">f4", "int64_t": ">i8", "int32_t": ">i4", "int16_t": ">i2", "int8_t": "i1",
         "byte": "u1", "boolean": "i1"}


class LogError(RuntimeError):
    pass


def wire_dtype(lcm_type):
    """The structured dtype of lcm_type's encoding (fingerprint first); fixed-size fields only."""
    fields = [("_fingerprint", ">u8")]
    for name, typename, dims in zip(lcm_type.__slots__, lcm_type.__typenames__, lcm_type.__dimensions__):
        if typename not in _WIRE or (dims and not all(isinstance(d, int) for d in dims)):
            raise TypeError(f"{lcm_type.__name__}.{name}: {typename}{dims or ''} is not a fixed-size primitive field")
        fields.append((name, _WIRE[typename], tuple(dims or ())))
    return np.dtype(fields)


def events(path):
    """(channel, data offset, data length, timestamp [us]) of every whole event in the log file, and its
    bytes. An event cut off at the end of the file (a logger stopped mid-write) ends the log, as LCM's own
    reader does; a wrong sync word anywhere else is an error naming the byte offset."""
    raw = pathlib.Path(path).read_bytes()
    out, at = [], 0
    while at + _HEADER.size <= len(raw):
        sync, _, t_us, n_channel, n_data = _HEADER.unpack_from(raw, at)
        if sync != SYNC:
            raise LogError(f"{path}: byte {at}: not an LCM log event (sync word 0x{sync:08X})")
        start = at + _HEADER.size
        if start + n_channel + n_data > len(raw):
            break
        out.append((raw[start:start + n_channel].decode("utf-8", "replace"), start + n_channel, n_data, t_us))
        at = start + n_channel + n_data
    return out, raw


def messages(path, channel, lcm_type):
    """Field name -> array over every message on channel in the log (vectors as rows), or None if none;
    integer fields as int64 and booleans as bool, as lcm-gen's decode followed by numpy.array gives them."""
    evs, raw = events(path)
    dtype = wire_dtype(lcm_type)
    mine = [(off, n) for ch, off, n, _ in evs if ch == channel]
    if not mine:
        return None
    sizes = {n for _, n in mine}
    if sizes != {dtype.itemsize}:
        raise LogError(f"{path}: {channel}: messages of {sorted(sizes)} bytes, {lcm_type.__name__} encodes to "
                       f"{dtype.itemsize}: a log written before the message type changed?")
    rec = np.frombuffer(b"".join(raw[off:off + n] for off, n in mine), dtype=dtype)
    fingerprint = struct.unpack(">Q", lcm_type._get_packed_fingerprint())[0]
    bad = np.flatnonzero(rec["_fingerprint"] != fingerprint)
    if len(bad):
        raise LogError(f"{path}: {channel} message {bad[0]}: fingerprint 0x{int(rec['_fingerprint'][bad[0]]):016X} is not "
                       f"this build's {lcm_type.__name__} (0x{fingerprint:016X}): a log written before the type changed?")
    out = {}
    for name, typename in zip(lcm_type.__slots__, lcm_type.__typenames__):
        v = rec[name]
        out[name] = v != 0 if typename == "boolean" else v.astype(np.float64 if v.dtype.kind == "f" else np.int64)
    return out


def types():
    from varimp import ground_truth_t, telemetry_t
    return {"telemetry": telemetry_t, "ground_truth": ground_truth_t}


def read_logs(paths):
    """{"telemetry": arrays or None, "ground_truth": arrays or None} from log files in any order (each file
    may hold either channel or both, as lcm-logger writes them)."""
    got = {"telemetry": None, "ground_truth": None}
    for p in paths:
        for key, t in types().items():
            part = messages(p, CHANNELS[key], t)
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
