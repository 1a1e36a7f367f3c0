"""varimp-mcap: LCM logs (written here with the generated types) to MCAP, read back with the mcap library:
one message per LCM event on each topic, the same values, Foxglove's PoseInFrame for the TCP, NaN as null,
other channels left out, a bad argument refused with usage; a lock-step log on its simulated time (the step x
1 ms), a real-time one on its events' wall clock."""

import json
import math
import subprocess

import lcm
from mcap.reader import make_reader

from conftest import ROOT
from varimp import ground_truth_t, telemetry_t

TOOL = ROOT / ".venv" / "bin" / "varimp-mcap"


def write_log(path, n, lockstep=True):
    """n steps logged at twice real time (events 500 us apart): a lock-step run ahead of the wall clock."""
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k in range(n):
        utime = (
            1000 * k if lockstep else 7_000_000_000 + 1000 * k
        )  # lock-step: the step x 1 ms; else the clock it ran on
        tm = telemetry_t()
        tm.seq, tm.plant_step, tm.utime_us = k, k, utime
        tm.q_rad = [0.1 * k + i for i in range(7)]
        tm.O_p_EE_m = [0.5, 0.01 * k, 0.4]
        tm.O_quat_EE = [1.0, 0.0, 0.0, 0.0]
        tm.tank_energy_J = float("nan") if k == 2 else 1.0
        log.write_event(500 * k, "VARIMP_TELEMETRY", tm.encode())
        gt = ground_truth_t()
        gt.step, gt.utime_us = k, utime
        gt.O_p_TCP_m = [0.5, 0.02 * k, 0.4]
        gt.O_quat_TCP = [1.0, 0.0, 0.0, 0.0]
        log.write_event(500 * k + 1, "VARIMP_GROUND_TRUTH", gt.encode())
    log.write_event(99999, "SOMETHING_ELSE", b"x")
    log.close()


def test_logs_to_mcap_and_back(tmp_path):
    write_log(tmp_path / "run.lcmlog", 5)
    out = tmp_path / "run.mcap"
    r = subprocess.run([str(TOOL), str(tmp_path / "run.lcmlog"), str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["skipped_other_channels"] == 1
    got = {}
    with open(out, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            got.setdefault(channel.topic, []).append((schema.name, message.log_time, json.loads(message.data)))
    assert {t: len(v) for t, v in got.items()} == {
        "/varimp/telemetry": 5,
        "/varimp/ground_truth": 5,
        "/varimp/tcp_pose": 5,
        "/varimp/tcp_pose_desired": 5,
        "/varimp/tcp_pose_true": 5,
    }
    name, t_ns, tm3 = got["/varimp/telemetry"][3]
    assert name == "varimp.telemetry_t" and t_ns == 3_000_000 and math.isclose(tm3["q_rad"][4], 4.3)
    assert got["/varimp/telemetry"][2][2]["tank_energy_J"] is None  # NaN: null in JSON
    name, _, pose = got["/varimp/tcp_pose"][4]
    assert (
        name == "foxglove.PoseInFrame" and pose["frame_id"] == "O" and math.isclose(pose["pose"]["position"]["y"], 0.04)
    )
    assert pose["pose"]["orientation"] == {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}
    assert math.isclose(got["/varimp/tcp_pose_true"][4][2]["pose"]["position"]["y"], 0.08)


def log_times(tmp_path, lockstep):
    write_log(tmp_path / "run.lcmlog", 5, lockstep)
    out = tmp_path / "run.mcap"
    r = subprocess.run([str(TOOL), str(tmp_path / "run.lcmlog"), str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with open(out, "rb") as f:
        return [m.log_time for _, c, m in make_reader(f).iter_messages() if c.topic == "/varimp/ground_truth"]


def test_a_lockstep_log_replays_on_simulated_time_a_real_time_one_on_the_wall_clock(tmp_path):
    assert log_times(tmp_path, lockstep=True) == [1_000_000 * k for k in range(5)]  # 4 ms of steps span 4 ms
    assert log_times(tmp_path, lockstep=False) == [1000 * (500 * k + 1) for k in range(5)]  # the events' times


def test_bad_arguments(tmp_path):
    r = subprocess.run(
        [str(TOOL), str(tmp_path / "missing.lcmlog"), str(tmp_path / "out.mcap")], capture_output=True, text=True
    )
    assert r.returncode == 1 and "missing.lcmlog" in r.stderr and not (tmp_path / "out.mcap").exists()
    r = subprocess.run(
        [str(TOOL), str(tmp_path / "x.lcmlog"), str(tmp_path / "out.txt")], capture_output=True, text=True
    )
    assert r.returncode == 2 and r.stderr.startswith("usage:")
