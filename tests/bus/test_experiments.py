"""The experiment runners end to end, shortened: paper 1's door experiment (4 runs of 8 s, then a run with a
nearly empty energy tank: the depletion fault) and paper 2's
non-repetitive field experiment (1 subject, 1 trial, 3 laws), each run logged, the report made from the
logs (netns: udp_multicast)."""

import json
import math
import os
import pathlib
import subprocess
import sys
import tomllib

import pytest
import tomli_w

from conftest import ROOT
from varimp_tools import protocol

TANK_DEPLETED = protocol.values(protocol.load_dbc(), "CtrlStatus", "Status")["TANK_DEPLETED"]  # a status bit
ENV = {**os.environ, "PYTHONPATH": f"{ROOT / 'tools'}:{ROOT / 'build' / 'gen' / 'lcm' / 'python'}"}


def tool(*args, rc=0):
    p = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, env=ENV, timeout=600)
    assert p.returncode == rc, p.stderr
    return p.stdout if rc == 0 else p.stderr


@pytest.mark.netns_only
def test_door_experiment_runs_and_reports(tmp_path):
    tool(
        "varimp_tools.door_experiment",
        "run",
        "--no-rrd",
        "--out",
        str(tmp_path),
        "--can",
        "udpmc:239.74.163.2:43113",
        "--duration-s",
        "8",
        "--open-s",
        "4",
    )
    out = tool("varimp_tools.door_experiment", "report", "--out", str(tmp_path))
    m = json.loads((tmp_path / "metrics.json").read_text())
    plan = json.loads((tmp_path / "plan.json").read_text())
    for case in ("case1", "case2", "case3", "intervention"):
        assert m[case]["valid"] and m[case]["done"], m[case]
        assert abs(m[case]["opened_angle_rad"] - plan["target_rad"]) < 0.0873 and m[case]["tank_min_J"] > 0.2
    report = (tmp_path / "report.md").read_text()
    assert "| tracking error, free: RMS / peak [mm] |" in report and "## Paper 1's claims against our data" in report
    for fig in ("fig5ab_error_force.png", "fig4a_paths_stiffness.png", "fig4b_tank.png", "fig5c_intervention.png"):
        assert (tmp_path / fig).stat().st_size > 10000
    assert "Case 1" in out
    tank_depletes(tmp_path, plan)


def tank_depletes(tmp_path, plan):
    """Fault: the tank depletes. Case 1 with a tank of 0.1 uJ above T_l: where the varying stiffness would take
    more than the tank holds, the tank cuts it (the applied translational stiffness is K_c, Case 1's average along
    the path, exactly), raises TANK_DEPLETED in telemetry for those steps only (not latched), and never falls
    below T_l."""
    import lcm
    import numpy as np

    from varimp import telemetry_t
    from varimp_tools.logged_run import run_logged

    run = plan["runs"]["case1"]
    cfg = tmp_path / "tank.ctrl.toml"
    cfg.write_text(
        pathlib.Path(run["config"])
        .read_text()
        .replace("[door]\n", "[door]\ntank_T0_J = 0.2\ntank_T_low_J = 0.2\ntank_T_high_J = 0.2000001\n", 1)
    )
    logs = {k: tmp_path / f"tank.{k}.lcmlog" for k in ("telemetry", "ground_truth")}
    run_logged("udpmc:239.74.163.2:43113", run["scene"], cfg, logs)
    tm = [telemetry_t.decode(e.data) for e in lcm.EventLog(str(logs["telemetry"]), "r")]
    depleted = np.array([m.status_bits & TANK_DEPLETED != 0 for m in tm])
    assert not any(m.fault_bits for m in tm)  # reported, never latched
    K = np.array([m.K_trans_N_m for m in tm])
    print(f"tank: depleted in {depleted.sum()} of {len(tm)} steps, minimum {min(m.tank_energy_J for m in tm):.7f} J")
    assert 0 < depleted.sum() < len(tm)
    assert min(m.tank_energy_J for m in tm) >= 0.2 - 1e-12
    K_c = np.array(plan["K_c_N_m"]["1"])  # Case 1's average stiffness along the path
    K_c = 0.5 * (K_c + K_c.T)
    print(f"tank: |K - K_c| up to {np.abs(K[~depleted] - K_c.reshape(9)).max():.1f} N/m where not cut")
    assert np.allclose(K[depleted], K_c.reshape(9), atol=1e-6)  # the varying part cut
    assert np.abs(K[~depleted] - K_c.reshape(9)).max() > 50.0  # and present elsewhere


@pytest.mark.netns_only
def test_guided_experiment_runs_and_reports(tmp_path):
    tool(
        "varimp_tools.guided_experiment",
        "run",
        "--experiment",
        "field_nonrep",
        "--out",
        str(tmp_path),
        "--subjects",
        "1",
        "--trials",
        "1",
    )
    tool("varimp_tools.guided_experiment", "report", "--out", str(tmp_path))
    rows = json.loads((tmp_path / "metrics.json").read_text())
    E = {r["law"]: r["E"] for r in rows}
    assert set(E) == {"off", "velocity", "adaptive"} and E["adaptive"] < E["off"]
    report = (tmp_path / "report.md").read_text()
    assert "total error E" in report and "## Paper 2's claims against our data" in report
    assert (tmp_path / "fig_error_disturbance.png").stat().st_size > 10000
    # a rerun recording per run beside its logs (the runner's default), one sample per logged step
    from rerun.chunk import RrdReader

    from varimp_tools.run_log import read_run

    plan = json.loads((tmp_path / "plan.json").read_text())
    for job in plan["jobs"]:
        assert job["rrd"] == str(tmp_path / "runs" / f"{job['name']}.rrd")
    job = plan["jobs"][-1]
    tm, gt, _ = read_run(job["log"])
    rows = {}
    for c in RrdReader(job["rrd"]).stream():
        rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows
    assert rows["/series/tank_J"] == len(tm["seq"]) and rows["/world/robot/panda_hand"] == len(gt["step"])


@pytest.mark.netns_only
def test_guided_run_with_a_safety_reaction_is_invalid_and_fails_the_runner(tmp_path):
    """A fault mid-run: the adaptive law's controller bounds the human wrench at 2 N, which the simulated
    subject exceeds once the target speeds up, so the controller refuses the hand (WRENCH_BOUND) from then on.
    That run is invalid, named with its reason, excluded from the statistics, and both run and report exit 1
    unless --allow-invalid."""
    cfgs = tmp_path / "configs"
    cfgs.mkdir()
    for law in ("off", "velocity", "adaptive"):
        text = (ROOT / "firmware" / "app" / "configs" / "paper2" / f"field_nonrep_{law}.toml").read_text()
        if law == "adaptive":
            text = text.replace("[guided]\n", "[guided]\nwrench_bound_N = 2.0\n", 1)
        (cfgs / f"field_nonrep_{law}.toml").write_text(text)
    out = tmp_path / "out"
    err = tool(
        "varimp_tools.guided_experiment",
        "run",
        "--experiment",
        "field_nonrep",
        "--out",
        str(out),
        "--subjects",
        "1",
        "--trials",
        "1",
        "--configs",
        str(cfgs),
        "--practice-trials",
        "0",
        rc=1,
    )
    assert (
        "invalid run s1_t1_adaptive: controller refused the human wrench (WRENCH_BOUND)" in err
        and "1 of 3 runs invalid" in err
    )
    assert "s1_t1_off" not in err and "s1_t1_velocity" not in err
    err = tool("varimp_tools.guided_experiment", "report", "--out", str(out), rc=1)
    assert "invalid run s1_t1_adaptive" in err
    tool("varimp_tools.guided_experiment", "report", "--out", str(out), "--allow-invalid")
    rows = {r["law"]: r for r in json.loads((out / "metrics.json").read_text())}
    assert not rows["adaptive"]["valid"] and rows["off"]["valid"] and rows["velocity"]["valid"]
    report = (out / "report.md").read_text()
    assert "2 of 3 valid" in report and "## Invalid runs (excluded from every number below)" in report
    assert "- s1_t1_adaptive: controller refused the human wrench" in report
    # a practice trial that fails leaves no practised subject: the recorded trial says which practice trial and why
    err = tool(
        "varimp_tools.guided_experiment",
        "run",
        "--experiment",
        "field_nonrep",
        "--out",
        str(tmp_path / "practised"),
        "--subjects",
        "1",
        "--trials",
        "1",
        "--configs",
        str(cfgs),
        "--practice-trials",
        "2",
        rc=1,
    )
    assert (
        "invalid run s1_t1_adaptive: practice trial s1_p1_adaptive is invalid: controller refused the human wrench "
        "(WRENCH_BOUND)"
    ) in err and "1 of 3 runs invalid" in err
    plan = json.loads((tmp_path / "practised" / "plan.json").read_text())
    assert [p["name"] for p in plan["practice"] if not p["valid"]] == ["s1_p1_adaptive", "s1_p2_adaptive"]


@pytest.mark.netns_only
@pytest.mark.parametrize(
    "experiment,field",
    [
        ("field_nonrep", {"kind": "linear", "k_N_m": [40.0, 10.0], "b_Ns_m": [-3.0, 6.0]}),
        (
            "field_rep",
            {
                "kind": "periodic",
                "k_N_m": [10.0, 40.0],
                "wk_rad_m": [100.0, 200.0],
                "b_Ns_m": [-2.0, 4.0],
                "wb_rad_m": [60.0, 30.0],
            },
        ),
    ],
)
def test_guided_experiment_on_a_users_field(tmp_path, experiment, field):
    """Any linear or periodic field a user gives: anisotropic, with negative damping along x. Every run valid,
    the report made, E and J finite for each law; the repetitive one counts its iterations."""
    base = tomllib.loads(
        (
            ROOT
            / "sim_plant"
            / "scenes"
            / ("field_linear.toml" if field["kind"] == "linear" else "field_periodic.toml")
        ).read_text()
    )
    base["field"] = {**base["field"], **field}
    scene = tmp_path / "my_field.toml"
    scene.write_text(tomli_w.dumps(base))
    out = tmp_path / "out"
    tool(
        "varimp_tools.guided_experiment",
        "run",
        "--experiment",
        experiment,
        "--scene",
        str(scene),
        "--out",
        str(out),
        "--subjects",
        "1",
        "--trials",
        "1",
    )
    tool("varimp_tools.guided_experiment", "report", "--out", str(out))
    rows = json.loads((out / "metrics.json").read_text())
    assert len(rows) == 3 and all(r["valid"] for r in rows)
    assert all(math.isfinite(r["E"]) and math.isfinite(r["J"]) and r["E"] > 0 for r in rows)
    if experiment == "field_rep":
        assert all(len(r["E_pass"]) == 4 for r in rows)
    plan = json.loads((out / "plan.json").read_text())
    assert plan["scene"]["field"]["b_Ns_m"] == field["b_Ns_m"]
