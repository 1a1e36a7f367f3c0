"""The fault study (make fault-study): the Colgate-Schenkel bound against hand-computed cases, a faulty link is the
same run for the same seed and counts what it did, and the quick grid writes its report, figure and boundary with
the watchdog's reaction where the loss is too high."""

import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from varimp_tools import fault_metrics, locations, run_log
from varimp_tools.logged_run import run_logged

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_bound_by_hand():
    T = 1e-3
    # no delay: b > K T / 2 + |B| (Colgate and Schenkel's closed form)
    assert math.isclose(fault_metrics.required_damping(1000.0, 20.0, T), 0.5 + 20.0, rel_tol=1e-6)
    assert math.isclose(fault_metrics.stiffness_bound(20.0, T), 2 * 20.0 / T, rel_tol=1e-6)
    # a state n steps old, B = 0: Re{(1 - e^-jw) e^-jnw} / (2 (1 - cos w)) peaks at w -> 0 with (2n + 1) / 2
    # (n = 1: (cos w - cos 2w) / (2 (1 - cos w)) = (1 + 2 cos w) / 2)
    for n in (1, 2, 5, 10):
        assert math.isclose(fault_metrics.stiffness_bound(20.0, T, n), 20.0 / ((2 * n + 1) / 2 * T), rel_tol=1e-6)


LOSS = 0.003


def faulty_run(tmp_path, name, seed):
    scene = ROOT / "sim_plant" / "scenes" / "field_linear.toml"
    config = ROOT / "firmware" / "app" / "configs" / "paper2" / "field_nonrep_off.toml"
    logs = {k: tmp_path / f"{name}.{k}.lcmlog" for k in ("telemetry", "ground_truth")}
    bus = f"shm:faulty-{os.getpid()}-{name}"
    # a lost frame is a wait that runs out: 100 ms, longer than the VM's stalls, so that no answer comes late
    plant, ctrl = run_logged(
        f"faulty:drop={LOSS},seed={seed},clock=steps:{bus}",
        scene,
        config,
        logs,
        ("--duration-s", "3", "--lockstep-wait-ms", "100", "--watchdog-ms", "20"),
        ctrl_uri=f"faulty:drop={LOSS},seed={seed + 1},clock=steps:{bus}",
    )
    return logs, plant, ctrl


def gt_bytes(logs):
    evs, raw = run_log.events(logs["ground_truth"])
    return b"".join(raw[off : off + n] for ch, off, n, _ in evs if ch == run_log.CHANNELS["ground_truth"])


def test_a_faulty_link_is_the_same_run_for_a_seed(tmp_path):
    """0.3 % of each side's frames lost: the same seed gives the same losses, the same missed steps and the same
    ground truth byte for byte; another seed other ones. Both summaries count what their model did."""
    a, b, c = (faulty_run(tmp_path, n, s) for n, s in (("a", 5), ("b", 5), ("c", 9)))
    # what each side sends: the plant a state and the human's wrench a step and its status every 10th, the
    # controller a command a state it heard and its status every 10th answered
    sent = {1: 2 * 3000 + 300, 2: 1.1 * a[2]["answered"]}
    keys = ("fault_dropped", "fault_errors", "fault_busoff", "fault_reordered", "fault_delayed")
    # the plant's frames are the same every run, so are their faults; the controller's CtrlStatus carries a
    # wall-clock step time, so its own fate varies (each ID draws from its own stream: the commands' do not)
    assert {k: a[1][k] for k in keys} == {k: b[1][k] for k in keys}
    for side in (1, 2):
        n = sent[side]
        assert abs(a[side]["fault_dropped"] - LOSS * n) < 5 * math.sqrt(n * LOSS * (1 - LOSS)), (n, a[side])
        assert a[side]["fault_dropped"] > 0
    assert a[1]["commands"] == b[1]["commands"] < a[1]["steps"] == 3000
    assert gt_bytes(a[0]) == gt_bytes(b[0]) != gt_bytes(c[0])
    assert a[1]["brake_step"] == -1, a[1]  # isolated misses stay under the 20 ms watchdog


def test_the_quick_study_writes_its_report(tmp_path):
    out = tmp_path / "faults"
    r = subprocess.run(
        [sys.executable, "-m", "varimp_tools.fault_study", "run", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    data = json.loads((out / "cells.json").read_text())
    cells = {c["name"]: c for c in data["cells"]}
    assert len(cells) == 8
    clean = cells["door_r1e-06_d0_l0"]
    assert clean["valid"] and clean["metrics"]["frames_lost"] == 0 and clean["metrics"]["tank_min_J"] > 0
    lossy = cells["door_r1e-06_d0_l0.2"]
    # a fifth of the frames lost each way: three missed steps in a row come within the first second, and the watchdog
    # brakes the arm (the safety reaction the report names)
    assert (
        not lossy["valid"] and lossy["metrics"]["braked_at_s"] < 1.0 and "WATCHDOG" in lossy["metrics"]["plant_faults"]
    )
    assert lossy["metrics"]["frames_lost"] > 100
    assert cells["field_off_d0_l0"]["valid"], cells["field_off_d0_l0"]["invalid_reason"]
    report = (out / "report.md").read_text()
    assert (
        "Colgate-Schenkel" in report
        and "measured largest delay" in report
        and (out / "heatmap.png").stat().st_size > 5000
    )
    K = clean["metrics"]["K_trans_N_m"]
    B = clean["metrics"]["D_trans_Ns_m"]
    assert f"| 1e-06 | {K:.0f} | {B:.1f} |" in report
    assert np.isfinite([K, B]).all() and K > 0 and B > 0


@pytest.mark.parametrize(
    "uri, why",
    [
        ("faulty:drop=2:shm:x", "faulty: drop must be a number in [0, 1], got '2'"),
        ("faulty:lose=0.1:shm:x", "faulty: 'lose' is no option"),
        ("faulty:drop=0.1", "faulty: expected faulty:OPTION=VALUE,...:URI"),
        ("faulty:drop=0.1:faulty:drop=0.1:shm:x", "faulty: one fault model per link"),
    ],
)
def test_a_bad_fault_model_is_refused_naming_the_option(uri, why):
    for prog in ("varimp_plant", "varimp_ctrl"):
        r = subprocess.run([str(locations.program(prog)), "--can", uri], capture_output=True, text=True, timeout=30)
        assert r.returncode == 2 and f"{prog}: cannot open --can {uri}: {why}" in r.stderr, (prog, r.stderr)


def test_a_wall_clock_delay_is_refused_in_lock_step():
    """In lock-step every held command would be stale: the programs say so and point at --state-delay-ms."""
    bus = f"shm:delay-{os.getpid()}"
    try:
        for prog in ("varimp_plant", "varimp_ctrl"):
            r = subprocess.run(
                [str(locations.program(prog)), "--can", f"faulty:delay_ms=2:{bus}", "--lockstep"],
                capture_output=True,
                text=True,
                timeout=30,
            )
            assert r.returncode == 2 and "in lock-step every held command is stale" in r.stderr, (prog, r.stderr)
            assert "--state-delay-ms" in r.stderr
    finally:
        (pathlib.Path("/dev/shm") / f"varimp-can-{bus[4:]}").unlink(missing_ok=True)
