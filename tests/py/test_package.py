"""The Python tools as an installed package: the direct dependencies in tools/pyproject.toml pin exactly the
versions of the lock file tools/requirements.txt, every console script is installed and starts in a bare
shell, and the generated LCM types import without any path set."""

import re
import subprocess
import tomllib

from conftest import ROOT

PYPROJECT = tomllib.loads((ROOT / "tools" / "pyproject.toml").read_text())
BARE = {"PATH": "/usr/bin:/bin", "HOME": "/tmp"}


def pins(lines):
    out = {}
    for line in lines:
        m = re.fullmatch(r"\s*([A-Za-z0-9_.-]+)(\[[^\]]*\])?==([^\s#]+)\s*(#.*)?", line)
        if m:
            out[m.group(1).lower().replace("_", "-")] = m.group(3)
    return out


def test_pyproject_pins_the_lock_files_versions():
    direct = pins(PYPROJECT["project"]["dependencies"])
    locked = pins((ROOT / "tools" / "requirements.txt").read_text().splitlines())
    assert direct and all(locked.get(name) == v for name, v in direct.items()), {
        n: (v, locked.get(n)) for n, v in direct.items()
    }


def test_every_console_script_starts_in_a_bare_shell_and_prints_the_version():
    version = (ROOT / "tools" / "VERSION").read_text().strip()
    for name in PYPROJECT["project"]["scripts"]:
        r = subprocess.run(
            [str(ROOT / ".venv" / "bin" / name), "--version"], capture_output=True, text=True, env=BARE, timeout=120
        )
        assert r.returncode == 0 and version in r.stdout, (name, r.stderr[-500:])


def test_the_lcm_types_and_the_tools_import_without_a_path():
    r = subprocess.run(
        [
            str(ROOT / ".venv" / "bin" / "python"),
            "-c",
            "import varimp, varimp_tools; "
            "from varimp import telemetry_t, ground_truth_t, human_force_t; print(varimp_tools.__version__)",
        ],
        capture_output=True,
        text=True,
        env=BARE,
        cwd="/",
        timeout=60,
    )
    assert r.returncode == 0, r.stderr


def test_c_programs_print_the_same_version():
    version = (ROOT / "tools" / "VERSION").read_text().strip()
    for prog in ("varimp_ctrl", "varimp_plant", "varimp_canprobe", "varimp_math"):
        r = subprocess.run(
            [str(ROOT / "build" / "bin" / prog), "--version"], capture_output=True, text=True, timeout=30
        )
        assert r.returncode == 0 and r.stdout.strip() == f"{prog} {version}", (prog, r.stdout, r.stderr)


def test_argument_errors_exit_2_with_usage():
    """argparse's convention on every tool: a bad argument is exit 2 with the usage line, before any work."""
    bin_ = ROOT / ".venv" / "bin"
    for argv in (
        [bin_ / "varimp-door", "run", "--opening-deg", "200"],
        [bin_ / "varimp-door", "run", "--runs", "case1"],
        [bin_ / "varimp-experiment", "run", "--experiment", "nope", "--out", "/tmp/x"],
        [bin_ / "varimp-experiment", "run", "--experiment", "field_nonrep", "--out", "/tmp/x", "--subjects", "0"],
        [bin_ / "varimp-mcap", "a.lcmlog", "out.txt"],
        [bin_ / "varimp-view", "--log", "a", "--save", "x.png"],
        [bin_ / "varimp-push", "--rate-hz", "0", "constant", "--force", "0", "0", "0"],
    ):
        r = subprocess.run(list(map(str, argv)), capture_output=True, text=True, env=BARE, cwd="/tmp", timeout=60)
        assert r.returncode == 2 and r.stderr.startswith("usage:"), (argv, r.returncode, r.stderr[-300:])
