"""Every command block of the README that starts a Python tool, as a new user runs it: in a clean
environment (no PYTHONPATH, only the venv's bin and the system's on PATH), from the repository root, the tool
starts and its --help exits 0 (the command's own arguments would run an experiment). The tools are the
installed console scripts (.venv/bin/varimp-*) or `python -m varimp_tools.<module>`."""

import re
import shlex
import subprocess
import tomllib

import pytest

from conftest import ROOT

VENV_BIN = ROOT / ".venv" / "bin"
SCRIPTS = set(tomllib.loads((ROOT / "tools" / "pyproject.toml").read_text())["project"]["scripts"])
CLEAN_ENV = {"PATH": f"{VENV_BIN}:/usr/bin:/bin", "HOME": "/tmp", "LANG": "C.UTF-8"}


def split(line):
    try:
        return shlex.split(line)
    except ValueError:  # prose, not a shell line (an apostrophe)
        return line.split()


def readme_tool_commands():
    """(line, argv that starts the tool) for each Python tool a README code block or inline command starts."""
    text = (ROOT / "README.md").read_text()
    found = []
    for block in re.findall(r"^```\n(.*?)^```", text, re.S | re.M):
        for line in block.replace("\\\n", " ").splitlines():
            words = split(line.split("#", 1)[0]) if line.strip() else []
            found += list(tool_argv(words, line))
    for inline in re.findall(r"`([^`\n]*(?:varimp-[a-z]+|-m varimp_tools\.\w+)[^`\n]*)`", text):
        found += list(tool_argv(split(inline), inline))
    return found


def tool_argv(words, line):
    for i, w in enumerate(words):
        name = w.rsplit("/", 1)[-1]
        if name in SCRIPTS:
            yield line, [str(VENV_BIN / name)]
            return
        if w == "-m" and i + 1 < len(words) and words[i + 1].startswith("varimp_tools."):
            yield line, [str(VENV_BIN / "python"), "-m", words[i + 1]]
            return


COMMANDS = readme_tool_commands()


def test_the_readme_names_its_tools():
    names = {argv[-1].rsplit("/", 1)[-1] for _, argv in COMMANDS}
    assert SCRIPTS <= names, SCRIPTS - names  # every console script appears in the README
    for name in SCRIPTS:
        assert (VENV_BIN / name).exists(), f"{name} is not installed: make installs the tools (tools/install-deps.sh)"


@pytest.mark.parametrize(
    "line, argv", COMMANDS, ids=[f"{a[-1].rsplit('/', 1)[-1]}:{i}" for i, (_, a) in enumerate(COMMANDS)]
)
def test_each_readme_tool_starts_from_a_clean_shell(line, argv):
    r = subprocess.run(argv + ["--help"], capture_output=True, text=True, env=CLEAN_ENV, cwd=ROOT, timeout=120)
    assert r.returncode == 0 and "usage:" in r.stdout, (line, r.stderr[-1000:])
