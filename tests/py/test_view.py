"""varimp-view, headless: a recording saved from LCM logs (written here with the generated types) is read back
with rerun's RRD reader: the expected entities, one sample per logged step on the "step" timeline, the link
poses the URDF chain gives (checked against the firmware's own FK, varimp_math), the stiffness ellipsoid by
its stated rule, and the door panel at the logged angle; and a still picture drawn from the recording."""

import math
import subprocess

import lcm
import numpy as np
import pytest
from rerun.chunk import RrdReader

from conftest import ROOT
from varimp import ground_truth_t, telemetry_t
from varimp_tools import rrd_snapshot, view

N = 40
Q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]


def write_logs(tmp_path):
    tl, gl = (
        lcm.EventLog(str(tmp_path / "t.lcmlog"), "w", overwrite=True),
        lcm.EventLog(str(tmp_path / "g.lcmlog"), "w", overwrite=True),
    )
    for k in range(N):
        q = [x + 0.01 * k for x in Q0]
        gt = ground_truth_t()
        gt.step, gt.q_rad, gt.O_p_TCP_m, gt.door_angle_rad = k, q, [0.5, 0.001 * k, 0.4], 0.02 * k
        gt.O_W_human = [4.0, 0, 0, 0, 0, 0]
        gl.write_event(1000 * k, "VARIMP_GROUND_TRUTH", gt.encode())
        tm = telemetry_t()
        tm.plant_step, tm.O_p_EE_m, tm.O_p_EE_d_m = k, [0.5, 0.001 * k, 0.4], [0.5, 0.001 * k + 0.01, 0.4]
        tm.K_trans_N_m = [400.0, 0, 0, 0, 200.0, 0, 0, 0, 1000.0]
        tm.tank_energy_J = 1.0 - 0.01 * k
        tl.write_event(1000 * k, "VARIMP_TELEMETRY", tm.encode())
    tl.close()
    gl.close()
    scene = tmp_path / "door.toml"
    scene.write_text('[scene]\nkind = "door"\n[door]\nradius_m = 0.3\nhinge_offset_m = [0.02, -0.02]\n')
    return [tmp_path / "t.lcmlog", tmp_path / "g.lcmlog"], scene


def test_recording_read_back(tmp_path):
    logs, scene = write_logs(tmp_path)
    out = tmp_path / "run.rrd"
    r = subprocess.run(
        [
            str(ROOT / ".venv" / "bin" / "varimp-view"),
            "--log",
            *map(str, logs),
            "--scene",
            str(scene),
            "--save",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    rows, batches = {}, {}
    for c in RrdReader(out).stream():
        rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows
        batches.setdefault(c.entity_path, []).append(c.to_record_batch())
    for entity in (
        "/world/robot/panda_link3",
        "/world/robot/panda_hand",
        "/world/tcp",
        "/world/tcp_desired",
        "/world/stiffness",
        "/world/force/human",
        "/world/door",
        "/series/tank_J",
        "/series/fault_bits",
        "/series/status_bits",
    ):
        assert rows.get(entity) == N, (entity, rows.get(entity))  # one sample per logged step
    assert rows["/world/paths/tcp"] == 1 and "/world/robot/panda_link0/visual0/shape" in rows
    data = rrd_snapshot.columns(str(out))
    # the hand's frame is the flange's origin: the same as the firmware's FK (varimp_math fk) for the logged q
    k = 17
    q = [x + 0.01 * k for x in Q0]
    fk = subprocess.run(
        [str(ROOT / "build" / "bin" / "varimp_math"), "fk"],
        input=" ".join(map(str, q)) + "\n",
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    hand = rrd_snapshot.at_step(data["/world/robot/panda_hand"], "translation", k)[0]
    assert np.allclose(hand, [float(x) for x in fk[:3]], atol=1e-6), (hand, fk[:3])
    # K = diag(400, 200, 1000) N/m: half-axes 2, 1, 5 cm (1 cm per 200 N/m)
    h = sorted(rrd_snapshot.at_step(data["/world/stiffness"], "half_sizes", k)[0])
    assert np.allclose(h, [0.01, 0.02, 0.05], atol=1e-7)
    # the panel's centre half a radius from the (offset) hinge along the door at its logged angle
    centre = rrd_snapshot.at_step(data["/world/door"], "centers", k)[0]
    hinge = np.array([0.4635 + 0.02, 0.30 - 0.02])
    a = 0.02 * k
    assert np.allclose(centre[:2], hinge - 0.15 * np.array([math.sin(a), math.cos(a)]), atol=1e-6)
    assert rrd_snapshot.at_step(data["/series/tank_J"], "scalars", k)[0] == pytest.approx(1.0 - 0.01 * k)
    png = tmp_path / "still.png"
    assert rrd_snapshot.main([str(out), str(png), "--step", str(k)]) == 0 and png.stat().st_size > 10000


def test_bad_arguments(tmp_path):
    tool = str(ROOT / ".venv" / "bin" / "varimp-view")
    r = subprocess.run(
        [tool, "--log", str(tmp_path / "none.lcmlog"), "--save", str(tmp_path / "x.rrd")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1 and "none.lcmlog" in r.stderr
    r = subprocess.run([tool, "--log", "a", "--save", str(tmp_path / "x.png")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("usage:")
    r = subprocess.run([tool], capture_output=True, text=True)
    assert r.returncode == 2
    assert view.STIFFNESS_M_PER_N_M == 0.01 / 200.0 and view.FORCE_M_PER_N == 0.01 / 2.0  # the rules the README states


def test_a_corrupt_log_is_named_and_nothing_written(tmp_path):
    bad = tmp_path / "bad.lcmlog"
    bad.write_bytes(b"\x01" * 64)
    out = tmp_path / "x.rrd"
    r = subprocess.run(
        [str(ROOT / ".venv" / "bin" / "varimp-view"), "--log", str(bad), "--save", str(out)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1 and f"{bad}: byte 0: not an LCM log event" in r.stderr and not out.exists()
