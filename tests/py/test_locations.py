"""The tools find programs and data by one rule (varimp_tools.locations): an install prefix when
VARIMP_PREFIX is set, else the checkout they were installed from; never a path built from a source file."""

import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
PY = """
from varimp_tools import locations, protocol, plots
print(locations.data("dbc")); print(locations.data("scenes")); print(locations.program("varimp_ctrl"))
print(protocol.DBC_PATH); print(plots.VARIMP_MATH)
"""


def where(**env):
    clean = {k: v for k, v in os.environ.items() if k not in ("VARIMP_PREFIX", "VARIMP_BIN_DIR")}
    out = subprocess.run(
        [sys.executable, "-c", PY], env={**clean, **env}, capture_output=True, text=True, check=True, cwd="/"
    )
    return [pathlib.Path(line) for line in out.stdout.splitlines()]


def test_checkout_layout_by_default_and_every_path_exists():
    dbc, scenes, ctrl, dbc_path, math = where()
    assert dbc == ROOT / "firmware/protocol/varimp.dbc" == dbc_path and scenes == ROOT / "sim_plant/scenes"
    assert ctrl == ROOT / "build/bin/varimp_ctrl" and math == ROOT / "build/bin/varimp_math"
    assert dbc.is_file() and (scenes / "door.toml").is_file() and ctrl.is_file()


def test_an_install_prefix_moves_programs_and_data(tmp_path):
    dbc, scenes, ctrl, dbc_path, math = where(VARIMP_PREFIX=str(tmp_path))
    assert dbc == dbc_path == tmp_path / "share/varimp/varimp.dbc" and scenes == tmp_path / "share/varimp/scenes"
    assert ctrl == tmp_path / "bin/varimp_ctrl" and math == tmp_path / "bin/varimp_math"


def test_bin_dir_moves_the_programs_alone(tmp_path):
    dbc, _, ctrl, _, _ = where(VARIMP_BIN_DIR=str(tmp_path))
    assert ctrl == tmp_path / "varimp_ctrl" and dbc == ROOT / "firmware/protocol/varimp.dbc"


def test_door_experiment_help_shows_the_prefix_scene(tmp_path):
    (tmp_path / "share/varimp").mkdir(parents=True)
    (tmp_path / "share/varimp/varimp.dbc").write_bytes((ROOT / "firmware/protocol/varimp.dbc").read_bytes())
    clean = {k: v for k, v in os.environ.items() if k != "VARIMP_PREFIX"}
    out = subprocess.run(
        [sys.executable, "-m", "varimp_tools.door_experiment", "run", "--help"],
        capture_output=True,
        text=True,
        env={**clean, "VARIMP_PREFIX": str(tmp_path), "COLUMNS": "400"},
        cwd="/",
    )
    assert out.returncode == 0 and str(tmp_path / "share/varimp/scenes/door.toml") in out.stdout


def test_a_prefix_without_the_dbc_is_named(tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", "import varimp_tools.run_validity"],
        capture_output=True,
        text=True,
        env={**os.environ, "VARIMP_PREFIX": str(tmp_path)},
        cwd="/",
    )
    assert out.returncode == 1
    assert (
        f"{tmp_path}/share/varimp/varimp.dbc: the varimp DBC is not there (programs and data: {tmp_path} (VARIMP_PREFIX"
        in out.stderr
    )
