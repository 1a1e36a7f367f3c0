"""make install's tree runs on its own: cmake --install to a temporary prefix, the prefix then moved to
another place (so nothing can be found by a path compiled in or by the build tree), and from there, in another
working directory, the plant (its default URDF from PREFIX/share/varimp) and the controller run one lock-step
second on the bus (netns: udp_multicast)."""

import json
import shutil
import subprocess

import pytest

from conftest import ROOT, URIS


@pytest.mark.netns_only
def test_installed_tree_runs_a_lockstep_second_from_anywhere(tmp_path):
    staged = tmp_path / "staged"
    r = subprocess.run(
        ["cmake", "--install", str(ROOT / "build"), "--prefix", str(staged)], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    prefix = tmp_path / "moved" / "opt-varimp"
    prefix.parent.mkdir()
    shutil.move(str(staged), str(prefix))
    for f in (
        "bin/varimp_ctrl",
        "bin/varimp_plant",
        "share/varimp/varimp.dbc",
        "share/varimp/models/panda.urdf",
        "share/varimp/scenes/door.toml",
        "share/varimp/configs/paper2/grinding_ilc.toml",
        "share/varimp/systemd/varimp-ctrl.service",
        "share/varimp/lcm_types/varimp_telemetry_t.lcm",
    ):
        assert (prefix / f).exists(), f
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    plant = subprocess.Popen(
        [
            str(prefix / "bin" / "varimp_plant"),
            "--can",
            URIS["udpmc"],
            "--lockstep",
            "--duration-s",
            "1",
            "--scene",
            str(prefix / "share/varimp/scenes/free.toml"),
        ],
        cwd=elsewhere,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        ctrl = subprocess.run(
            [
                str(prefix / "bin" / "varimp_ctrl"),
                "--can",
                URIS["udpmc"],
                "--lockstep",
                "--no-lcm",
                "--damping",
                "5",
                "--idle-exit-s",
                "2",
            ],
            cwd=elsewhere,
            capture_output=True,
            text=True,
            timeout=120,
        )
        out, err = plant.communicate(timeout=120)
    finally:
        if plant.poll() is None:
            plant.kill()
            plant.wait()
    assert plant.returncode == 0 and ctrl.returncode == 0, (err, ctrl.stderr)
    p, c = json.loads(out), json.loads(ctrl.stdout)
    assert p["steps"] == 1000 and p["commands"] >= 995 and p["brake_step"] == -1, p
    assert c["answered"] >= 995 and c["faults"] == 0, c
    help_text = subprocess.run([str(prefix / "bin" / "varimp_plant"), "--help"], capture_output=True, text=True).stdout
    assert f"{prefix}/share/varimp/models/panda.urdf" in help_text  # found beside bin/, not in the source tree
    # the plant's MuJoCo engine is the copy beside the programs (its RPATH), not the build's venv
    libs = subprocess.run(["ldd", str(prefix / "bin" / "varimp_plant")], capture_output=True, text=True).stdout
    mujoco = next(l for l in libs.splitlines() if "libmujoco" in l)
    assert str(prefix) in mujoco and ".venv" not in mujoco, mujoco
    xml = subprocess.run(
        [
            str(prefix / "bin" / "varimp_plant"),
            "--engine",
            "mujoco",
            "--engine-xml",
            "--scene",
            str(prefix / "share" / "varimp" / "scenes" / "door.toml"),
        ],
        capture_output=True,
        text=True,
        cwd=elsewhere,
    )
    assert xml.returncode == 0 and "<connect" not in xml.stdout and 'name="hinged"' in xml.stdout, xml.stderr
