"""Renaming a DBC signal is a compile error of the programs that use it, not a start-up failure: the typed
frame layer and the codes (tools/varimp_tools/dbc_frames.py, dbc_codes.py) are regenerated from a DBC with
TorqueCommand.StateStep renamed,
and the controller's and the plant's nodes and bus glue no longer compile against it; against the real DBC they do (the
check can fail both ways). The compiler flags are the build's own (build/compile_commands.json)."""

import json
import os
import pathlib
import shlex
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DBC = ROOT / "firmware" / "protocol" / "varimp.dbc"
GLUE = (
    "firmware/core/ctrl_node.c",
    "sim_plant/bus/plant_node.c",
    "sim_plant/bus/plant_loop.cpp",
    "firmware/core/supervisor.c",
)


def generate(dbc, out_dir):
    (out_dir / "protocol").mkdir(parents=True)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "varimp_tools.dbc_frames",
            str(dbc),
            str(out_dir / "protocol" / "varimp_frames.h"),
            str(out_dir / "protocol" / "varimp_frames.c"),
        ],
        check=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT / "tools")},
    )
    subprocess.run(
        [sys.executable, "-m", "varimp_tools.dbc_codes", str(dbc), str(out_dir / "protocol" / "varimp_codes.h")],
        check=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT / "tools")},
    )


def syntax_check(source, include_first):
    """Compile one source as the build does, with include_first searched before every other include dir."""
    db = ROOT / "build" / "compile_commands.json"
    if not db.exists():
        pytest.fail(f"{db} missing: run make first")
    entry = next(e for e in json.loads(db.read_text()) if pathlib.Path(e["file"]) == ROOT / source)
    args = shlex.split(entry["command"]) if "command" in entry else entry["arguments"]
    out = args.index("-o")
    args = [args[0], f"-I{include_first}"] + [
        a for i, a in enumerate(args[1:], 1) if i not in (out, out + 1) and a != "-c"
    ]
    return subprocess.run(args + ["-fsyntax-only"], capture_output=True, text=True, cwd=entry["directory"])


@pytest.mark.parametrize("source", GLUE)
def test_a_renamed_signal_breaks_the_build(tmp_path, source):
    same, renamed = tmp_path / "same", tmp_path / "renamed"
    generate(DBC, same)
    changed = tmp_path / "renamed.dbc"
    text = DBC.read_text()
    for old, new in (("StateStep", "AnsweredStep"), ("PlantMode", "PlantFlags"), ("STATE_IMPLAUSIBLE", "IMPOSSIBLE")):
        text = text.replace(old, new)
    changed.write_text(text)
    generate(changed, renamed)
    ok = syntax_check(source, same)
    assert ok.returncode == 0, ok.stderr[-2000:]
    broken = syntax_check(source, renamed)
    assert broken.returncode != 0
    assert any(name in broken.stderr for name in ("StateStep", "PlantMode", "PLANT_MODE", "STATE_IMPLAUSIBLE")), (
        broken.stderr[-2000:]
    )
