"""The experiment runners end to end, shortened: paper 1's door experiment (4 runs of 8 s) and paper 2's
non-repetitive field experiment (1 subject, 1 trial, 3 laws), each run logged, the report made from the
logs (netns: udp_multicast)."""
import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT

ENV = {**os.environ, "PYTHONPATH": f"{ROOT / 'tools'}:{ROOT / 'build' / 'gen' / 'lcm' / 'python'}"}


def tool(*args):
    p = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, env=ENV, timeout=600)
    assert p.returncode == 0, p.stderr
    return p.stdout


@pytest.mark.netns_only
def test_door_experiment_runs_and_reports(tmp_path):
    tool("varimp_tools.door_experiment", "run", "--out", str(tmp_path), "--can", "udpmc:239.74.163.2:43113",
         "--duration-s", "8", "--open-s", "4")
    out = tool("varimp_tools.door_experiment", "report", "--out", str(tmp_path))
    m = json.loads((tmp_path / "metrics.json").read_text())
    plan = json.loads((tmp_path / "plan.json").read_text())
    for case in ("case1", "case2", "case3"):
        assert m[case]["final_angle_rad"] > 0.9 * plan["target_rad"] and m[case]["tank_min_J"] > 0.2
    report = (tmp_path / "report.md").read_text()
    assert "| tracking error, free: RMS / peak [mm] |" in report and "## Paper 1's claims against our data" in report
    for fig in ("fig5ab_error_force.png", "fig4a_paths_stiffness.png", "fig4b_tank.png", "fig5c_intervention.png"):
        assert (tmp_path / fig).stat().st_size > 10000
    assert "Case 1" in out


@pytest.mark.netns_only
def test_guided_experiment_runs_and_reports(tmp_path):
    tool("varimp_tools.guided_experiment", "run", "--experiment", "field_nonrep", "--out", str(tmp_path),
         "--subjects", "1", "--trials", "1")
    tool("varimp_tools.guided_experiment", "report", "--out", str(tmp_path))
    rows = json.loads((tmp_path / "metrics.json").read_text())
    E = {r["law"]: r["E"] for r in rows}
    assert set(E) == {"off", "velocity", "adaptive"} and E["adaptive"] < E["off"]
    report = (tmp_path / "report.md").read_text()
    assert "total error E" in report and "## Paper 2's claims against our data" in report
    assert (tmp_path / "fig_error_disturbance.png").stat().st_size > 10000
