"""The log reader (varimp_tools.run_log) against lcm-gen's own decode: logs written here with LCM's
EventLog from messages of random values, read back field by field (values, dtypes, shapes), the
telemetry aligned to its ground-truth row, each field converted (and each selection of rows made) only when
read; a foreign channel skipped, a cut-off last event ignored as LCM's
reader does, a wrong sync word, a wrong fingerprint and a wrong size refused with file and place named."""

import struct

import lcm
import numpy as np
import pytest

from varimp import ground_truth_t, human_force_t, telemetry_t
from varimp_tools import run_log


def random_message(t, rng):
    m = t()
    for name, typename, dims in zip(t.__slots__, t.__typenames__, t.__dimensions__):
        n = int(np.prod(dims)) if dims else 1
        if typename == "double":
            v = list(rng.normal(0, 1e3, n))
        elif typename == "float":
            v = [float(np.float32(x)) for x in rng.normal(0, 1e3, n)]
        elif typename == "boolean":
            v = [bool(x) for x in rng.integers(0, 2, n)]
        else:
            bits = {"int8_t": 8, "int16_t": 16, "int32_t": 32, "int64_t": 64}[typename]
            v = [int(x) for x in rng.integers(-(2 ** (bits - 1)), 2 ** (bits - 1) - 1, n, dtype=np.int64)]
        setattr(m, name, (v if dims else v[0]))
    return m


def write(path, events):
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k, (channel, data) in enumerate(events):
        log.write_event(1000 * k, channel, data)
    log.close()


@pytest.fixture
def run(tmp_path):
    rng = np.random.default_rng(7)
    tms, gts = [], []
    for k in range(50):
        g = random_message(ground_truth_t, rng)
        g.step = k
        gts.append(g)
        if k % 5 != 4:  # some steps unanswered
            t = random_message(telemetry_t, rng)
            t.plant_step = k if k != 3 else 999  # a step the ground truth does not have
            tms.append(t)
    write(tmp_path / "t.lcmlog", [("VARIMP_TELEMETRY", m.encode()) for m in tms] + [("OTHER", b"xyz")])
    write(tmp_path / "g.lcmlog", [("VARIMP_GROUND_TRUTH", m.encode()) for m in gts])
    return {"telemetry": tmp_path / "t.lcmlog", "ground_truth": tmp_path / "g.lcmlog"}, tms, gts


def same_as_lcm_decode(arrays, msgs, t):
    for name in t.__slots__:
        ref = np.array([getattr(t.decode(m.encode()), name) for m in msgs])
        got = arrays[name]
        assert got.dtype == ref.dtype and got.shape == ref.shape, name
        assert np.array_equal(got, ref), name


def test_arrays_equal_lcm_decode_and_steps_align(run):
    logs, tms, gts = run
    tm, gt, at = run_log.read_run(logs)
    same_as_lcm_decode(tm, tms, telemetry_t)
    same_as_lcm_decode(gt, gts, ground_truth_t)
    want = [m.plant_step if m.plant_step < 50 else -1 for m in tms]
    assert at.tolist() == want


def test_fields_are_converted_when_read_and_rows_selected_when_read(run):
    logs, tms, gts = run
    tm, gt, at = run_log.read_run(logs)
    assert list(tm) == list(telemetry_t.__slots__) and len(gt) == len(ground_truth_t.__slots__)
    assert set(tm._made) == {"plant_step"} and set(gt._made) == {"step"}  # what read_run aligns by, nothing else
    assert "q_rad" in tm and "nope" not in tm
    with pytest.raises(KeyError):
        tm["nope"]
    assert tm["q_rad"] is tm["q_rad"]  # converted once
    ok = at >= 0
    t, g = run_log.select_rows(tm, ok), run_log.select_rows(gt, at[ok])
    assert not t._made and not g._made
    answered = [m for m in tms if m.plant_step < 50]
    same_as_lcm_decode(t, answered, telemetry_t)
    same_as_lcm_decode(g, [gts[m.plant_step] for m in answered], ground_truth_t)


def test_read_logs_takes_files_in_any_order(run):
    logs, tms, gts = run
    got = run_log.read_logs([logs["ground_truth"], logs["telemetry"]])
    same_as_lcm_decode(got["telemetry"], tms, telemetry_t)
    assert run_log.read_logs([logs["ground_truth"]])["telemetry"] is None


def test_a_cut_off_last_event_ends_the_log(run):
    logs, tms, _ = run
    raw = logs["telemetry"].read_bytes()
    logs["telemetry"].write_bytes(raw[: -len(b"xyz") - len("OTHER") - 10])  # into the foreign event's header
    assert len(run_log.read_run(logs)[0]["seq"]) == len(tms)
    logs["telemetry"].write_bytes(raw[: -len(b"xyz") - len("OTHER") - 28 - 5])  # the last telemetry message cut
    assert len(run_log.read_run(logs)[0]["seq"]) == len(tms) - 1


def test_corrupt_logs_are_named(run, tmp_path):
    logs, tms, gts = run
    raw = bytearray(logs["ground_truth"].read_bytes())
    raw[len(raw) // 2 : len(raw) // 2 + 4] = b"\0\0\0\0"
    bad = tmp_path / "bad.lcmlog"
    bad.write_bytes(bytes(raw))
    with pytest.raises(run_log.LogError, match=r"bad.lcmlog: byte \d+: not an LCM log event"):
        run_log.read_run({**logs, "ground_truth": bad})
    m = bytearray(gts[0].encode())
    m[0] ^= 1  # the fingerprint
    write(bad, [("VARIMP_GROUND_TRUTH", gts[1].encode()), ("VARIMP_GROUND_TRUTH", bytes(m))])
    with pytest.raises(
        run_log.LogError, match="VARIMP_GROUND_TRUTH message 1: fingerprint 0x.* is not this build's ground_truth_t"
    ):
        run_log.read_run({**logs, "ground_truth": bad})
    write(bad, [("VARIMP_GROUND_TRUTH", human_force_t().encode())])
    with pytest.raises(run_log.LogError, match=r"messages of \[\d+\] bytes, ground_truth_t encodes to"):
        run_log.read_run({**logs, "ground_truth": bad})
    write(bad, [("OTHER", b"1")])
    with pytest.raises(run_log.LogError, match="no VARIMP_GROUND_TRUTH messages"):
        run_log.read_run({**logs, "ground_truth": bad})
    bad.write_bytes(b"")  # a logger that wrote nothing: nothing to map
    with pytest.raises(run_log.LogError, match="bad.lcmlog: no VARIMP_GROUND_TRUTH messages"):
        run_log.read_run({**logs, "ground_truth": bad})
    with pytest.raises(run_log.LogError, match="missing"):
        run_log.read_run({**logs, "ground_truth": tmp_path / "none.lcmlog"})


def test_the_wire_layout_is_lcms():
    m = ground_truth_t()
    m.step, m.q_rad = 5, [float(i) for i in range(7)]
    rec = np.frombuffer(m.encode(), dtype=run_log.wire_dtype(ground_truth_t))
    assert rec.dtype.itemsize == len(m.encode()) and rec["step"][0] == 5 and rec["q_rad"][0].tolist() == m.q_rad
    assert struct.pack(">Q", int(rec["_fingerprint"][0])) == ground_truth_t._get_packed_fingerprint()


def reference_index(raw):
    """Event by event, as LCM's reader walks a log (a 28-byte header: sync, number, time, lengths): (channel, data
    offset, data length, timestamp [us])."""
    out, at = [], 0
    while at + 28 <= len(raw):
        sync, _, t_us, n_ch, n_data = struct.unpack_from(">IqqII", raw, at)
        assert sync == 0xEDA1DA01
        if at + 28 + n_ch + n_data > len(raw):
            break
        out.append((raw[at + 28 : at + 28 + n_ch].decode(), at + 28 + n_ch, n_data, t_us))
        at += 28 + n_ch + n_data
    return out


@pytest.mark.parametrize(
    "layout",
    [
        "one channel",
        "interleaved",
        "a longer event inside",
        "another channel at the end",
        "cut off inside",
        "a single event",
    ],
)
def test_the_fast_index_is_the_event_walk(tmp_path, layout):
    """index() reads a log of one channel and size at once and the rest event by event: every layout gives
    what walking the log event by event gives."""
    rng = np.random.default_rng(3)
    gts = [random_message(ground_truth_t, rng).encode() for _ in range(40)]
    events = {
        "one channel": [("VARIMP_GROUND_TRUTH", m) for m in gts],
        "interleaved": [(("VARIMP_GROUND_TRUTH", "OTHER")[k % 2], m) for k, m in enumerate(gts)],
        "a longer event inside": [("VARIMP_GROUND_TRUTH", m + (b"x" if k == 17 else b"")) for k, m in enumerate(gts)],
        "another channel at the end": [("VARIMP_GROUND_TRUTH", m) for m in gts] + [("VARIMP_TELEMETRY", b"abc")],
        "cut off inside": [("VARIMP_GROUND_TRUTH", m) for m in gts],
        "a single event": [("VARIMP_GROUND_TRUTH", gts[0])],
    }[layout]
    path = tmp_path / "x.lcmlog"
    write(path, events)
    if layout == "cut off inside":
        path.write_bytes(path.read_bytes()[:-100])
    raw = path.read_bytes()
    names, ch, off, n, t_us, raw_read = run_log.index(path)
    assert raw_read[:] == raw  # the file mapped
    assert [(names[c], o, k, t) for c, o, k, t in zip(ch, off, n, t_us)] == reference_index(raw)
    assert len(ch) == len(events) - (layout == "cut off inside")
