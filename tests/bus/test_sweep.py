"""Sweeps on Dask distributed (varimp_tools.sweep), netns: a grid of 8 lock-step runs on a 2-worker
LocalCluster gives exactly the metrics of the serial runner (deterministic lock-step whatever the worker
count), and a run made to fail is retried once and then reported as failed, not lost."""

import json
import subprocess
import sys

import pytest

from conftest import ROOT
from varimp_tools import sweep
from varimp_tools.progress import Progress

GRID = """experiment = "field_nonrep"
laws = ["off", "adaptive"]
subjects = 2
trials = 1
seeds = [1, 2]
[scene]
"human.timing_variation" = 0.0
"""


def run(tmp_path, scheduler):
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    out = tmp_path / scheduler
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "varimp_tools.guided_experiment",
            "sweep",
            "--grid",
            str(grid),
            "--out",
            str(out),
            "--scheduler",
            scheduler,
            "--workers",
            "2",
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    return json.loads((out / "sweep.json").read_text()), p.stdout


@pytest.mark.netns_only
def test_a_local_cluster_sweep_equals_the_serial_runner(tmp_path):
    serial, _ = run(tmp_path, "serial")
    dask, stdout = run(tmp_path, "local")
    assert "dashboard http" in stdout and "(2 workers)" in stdout
    assert len(serial["rows"]) == len(dask["rows"]) == 8
    strip = lambda r: {k: v for k, v in r.items() if k != "log"}
    for a, b in zip(serial["rows"], dask["rows"]):
        assert a["valid"] and b["valid"], (a.get("invalid_reason"), b.get("invalid_reason"))
        assert strip(a) == strip(b), a["name"]  # every metric, exactly
    assert {r["law"] for r in dask["rows"]} == {"off", "adaptive"} and {r["seed"] for r in dask["rows"]} == {1, 2}
    E = {(r["seed"], r["subject"], r["law"]): r["E"] for r in dask["rows"]}
    assert len(set(E.values())) == 8  # eight different runs, not one repeated


@pytest.mark.netns_only
def test_a_failing_run_is_retried_then_reported(tmp_path):
    grid = {"experiment": "field_nonrep", "laws": ["off"], "subjects": 1, "trials": 1, "seeds": [1, 2]}
    jobs = sweep.plan(grid, tmp_path)
    jobs[1].job.config = str(tmp_path / "no_such_config.toml")  # the controller cannot start: the run fails
    with Progress(len(jobs), "run", "sweep") as bar:
        rows = sweep.run_dask(jobs, "local", 2, bar)
    assert [r["name"] for r in rows] == [j.job.name for j in jobs]
    assert rows[0]["valid"] and not rows[0].get("failed")
    assert rows[1]["failed"] and not rows[1]["valid"] and "run failed twice" in rows[1]["invalid_reason"]
    assert "no_such_config.toml" in rows[1]["invalid_reason"]
    attempts = (tmp_path / "runs" / f"{jobs[1].job.name}.attempts").read_text().splitlines()
    assert len(attempts) == 2  # the first try and Dask's one retry


def documented_grids():
    """Every grid the README and the sweep's docstring show, as (where, TOML text)."""
    text = (ROOT / "README.md").read_text()
    blocks = []
    for block in text.split("```")[1::2]:
        body = block.split("\n", 1)[1] if "\n" in block else ""
        if body.startswith('experiment = "'):
            blocks.append(("README.md", body))
    doc = sweep.__doc__
    start = doc.index("GRID.toml (")
    lines = doc[start:].split("\n")[1:]
    grid = []
    for line in lines[1:]:
        if not line.strip():
            break
        grid.append(line[4:].split("  #")[0].rstrip())
    blocks.append(("varimp_tools/sweep.py", "\n".join(grid) + "\n"))
    return blocks


def shortened(toml_text):
    """The same grid with one subject, one trial, the first seed and the first level: a run or two per point."""
    import tomllib

    import tomli_w

    g = tomllib.loads(toml_text)
    g["subjects"], g["trials"] = 1, 1
    for k in ("seeds", "levels"):
        if isinstance(g.get(k), list):
            g[k] = g[k][:1]
    return tomli_w.dumps(g)


@pytest.mark.netns_only
def test_every_documented_grid_runs(tmp_path):
    """A grid shown to users must run as shown (shortened): the README's example and the docstring's."""
    grids = documented_grids()
    assert {w for w, _ in grids} == {"README.md", "varimp_tools/sweep.py"}
    for i, (where, text) in enumerate(grids):
        grid = tmp_path / f"grid{i}.toml"
        grid.write_text(shortened(text))
        out = tmp_path / f"out{i}"
        p = subprocess.run(
            [
                sys.executable,
                "-m",
                "varimp_tools.guided_experiment",
                "sweep",
                "--grid",
                str(grid),
                "--out",
                str(out),
                "--scheduler",
                "serial",
            ],
            capture_output=True,
            text=True,
            timeout=900,
            cwd=ROOT,
        )
        assert p.returncode == 0, f"{where}: {p.stdout[-2000:]}{p.stderr[-2000:]}"
        rows = json.loads((out / "sweep.json").read_text())["rows"]
        assert rows and all(r["valid"] for r in rows), (where, [r.get("invalid_reason") for r in rows])
