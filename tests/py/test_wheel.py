"""The tools as a wheel, not the editable checkout: built from tools/, installed into a fresh venv (the pinned
dependencies borrowed from the project venv, nothing from the network), and with the programs and data of an
install prefix (cmake --install; VARIMP_PREFIX) a lock-step door case runs from another directory, and its
logs export to an MCAP that spans the case's simulated time. Nothing is found through the source tree."""

import json
import pathlib
import shutil
import subprocess
import sys
import uuid

from conftest import ROOT


def run(cmd, **kw):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=600, **kw)
    assert r.returncode == 0, (cmd, r.stdout[-2000:], r.stderr[-3000:])
    return r


def test_a_wheel_in_a_fresh_venv_runs_a_lockstep_door_case_from_anywhere(tmp_path):
    py = ROOT / ".venv" / "bin" / "python"
    src = tmp_path / "src"  # a copy: setuptools builds in place (build/, *.egg-info), the checkout stays clean
    shutil.copytree(ROOT / "tools", src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    run([py, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", tmp_path / "dist", src])
    (wheel,) = (tmp_path / "dist").glob("varimp_tools-*.whl")
    fresh = tmp_path / "fresh"
    run([sys.executable, "-m", "venv", fresh])
    run([fresh / "bin" / "python", "-m", "pip", "install", "--no-deps", "--no-index", wheel])
    # the dependencies (numpy, lcm, the generated LCM types, ...) from the project venv, appended
    # after the fresh venv's own: the project's editable varimp_tools finder (a .pth there) is not run
    fresh_site = pathlib.Path(
        run(
            [fresh / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]
        ).stdout.strip()
    )
    project_site = run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip()
    lcm_types = ROOT / "build" / "gen" / "lcm" / "python"  # the generated LCM types, as install-deps.sh adds them
    (fresh_site / "zz_project_deps.pth").write_text(f"{project_site}\n{lcm_types}\n")
    prefix = tmp_path / "prefix"
    run(["cmake", "--install", ROOT / "build", "--prefix", prefix])
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "VARIMP_PREFIX": str(prefix)}
    where = run(
        [
            fresh / "bin" / "python",
            "-c",
            "import varimp_tools, varimp_tools.locations as l; print(varimp_tools.__file__); print(l.data('dbc'))",
        ],
        cwd=elsewhere,
        env=env,
    ).stdout.split()
    assert where[0].startswith(str(fresh_site)) and where[1] == str(prefix / "share/varimp/varimp.dbc"), where
    out = elsewhere / "door"
    bus = f"shm:wheel{uuid.uuid4().hex[:8]}"
    try:
        run(
            [
                fresh / "bin" / "varimp-door",
                "run",
                "--runs",
                "case1,case2,case3",
                "--can",
                bus,
                "--out",
                out,
                "--no-rrd",
            ],
            cwd=elsewhere,
            env=env,
        )
    finally:
        pathlib.Path(f"/dev/shm/varimp-can-{bus[4:]}").unlink(missing_ok=True)
    runs = json.loads((out / "plan.json").read_text())["runs"]
    assert all(r["valid"] for r in runs.values()), {k: r["invalid_reason"] for k, r in runs.items()}
    assert runs["case1"]["plant"]["steps"] > 5000  # the plant's summary, read through the installed run_summary
    mcap = elsewhere / "case1.mcap"
    run(
        [fresh / "bin" / "varimp-mcap", out / "case1.telemetry.lcmlog", out / "case1.ground_truth.lcmlog", mcap],
        cwd=elsewhere,
        env=env,
    )
    from mcap.reader import make_reader

    with open(mcap, "rb") as f:
        times = [m.log_time for _, c, m in make_reader(f).iter_messages() if c.topic == "/varimp/ground_truth"]
    steps = runs["case1"]["plant"]["steps"]
    assert len(times) == steps and times[0] == 0 and times[-1] == (steps - 1) * 1_000_000, (steps, times[0], times[-1])
    print(f"MCAP of case 1: {steps} steps span {(times[-1] - times[0]) / 1e9:.3f} s")
