"""Formatting as code: the C and C++ of the tree pass clang-format (.clang-format) and the Python passes ruff's
formatter and linter (ruff.toml), every line at most 120 columns; and the checks see a file that breaks them."""

import shutil
import subprocess

from conftest import ROOT

RUFF = ROOT / ".venv" / "bin" / "ruff"


def c_sources():
    out = subprocess.run(["git", "ls-files", "*.c", "*.h", "*.cpp", "*.hpp"], cwd=ROOT, capture_output=True, text=True)
    files = [ROOT / f for f in out.stdout.split()]
    assert len(files) > 100
    return files


def test_the_c_and_cpp_pass_clang_format():
    assert shutil.which("clang-format"), "clang-format is missing (tools/install-deps.sh installs it)"
    r = subprocess.run(
        ["clang-format", "--dry-run", "--Werror", *map(str, c_sources())], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr[-3000:]
    long = [
        f"{p.relative_to(ROOT)}:{n}"
        for p in c_sources()
        for n, line in enumerate(p.read_text().splitlines(), 1)
        if len(line) > 120
    ]
    assert not long, long


def test_the_python_passes_ruff():
    for args in (["format", "--check"], ["check"]):
        r = subprocess.run([str(RUFF), *args, "."], cwd=ROOT, capture_output=True, text=True)
        assert r.returncode == 0, (args, r.stdout[-3000:], r.stderr[-1000:])


def test_the_checks_see_a_badly_formatted_file(tmp_path):
    bad_c = tmp_path / "bad.c"
    bad_c.write_text("int  f( int x ){return x;}\n")
    (tmp_path / ".clang-format").write_text((ROOT / ".clang-format").read_text())
    assert subprocess.run(["clang-format", "--dry-run", "--Werror", str(bad_c)], capture_output=True).returncode != 0
    bad_py = tmp_path / "bad.py"
    bad_py.write_text("import os\nx = ( 1,2 )\n")
    (tmp_path / "ruff.toml").write_text((ROOT / "ruff.toml").read_text())
    for args in (["format", "--check"], ["check"]):
        assert subprocess.run([str(RUFF), *args, str(bad_py)], cwd=tmp_path, capture_output=True).returncode != 0, args
