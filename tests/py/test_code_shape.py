"""The shape the glue must keep (issue "Glue as thin as the laws"): no function in firmware/app/ or sim_plant/
longer than 80 lines by ctags' start and end lines, so a program's main reads like a table of contents and
the loop bodies are named functions; and the bus glue comes from the DBC's generated typed frames, not from
signal names looked up as strings."""
import json
import pathlib
import re
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
MAX_LINES = 80


def functions(paths):
    out = subprocess.run(["ctags", "--output-format=json", "--fields=+ne", "--kinds-C=f", "--kinds-C++=f", "-f", "-",
                          *map(str, paths)], capture_output=True, text=True, check=True).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def glue_sources():
    return sorted(p for d in ("firmware/app", "sim_plant") for p in (ROOT / d).rglob("*")
                  if p.suffix in (".c", ".cpp", ".h", ".hpp"))


def test_no_function_in_the_programs_is_longer_than_80_lines():
    assert shutil.which("ctags"), "universal-ctags is missing (tools/install-deps.sh installs it)"
    tags = functions(glue_sources())
    assert len(tags) > 100 and any(t["name"] == "main" for t in tags)  # ctags read them all
    long = sorted((t["end"] - t["line"] + 1, f"{pathlib.Path(t['path']).relative_to(ROOT)}:{t['line']} {t['name']}")
                  for t in tags if "end" in t and t["end"] - t["line"] + 1 > MAX_LINES)
    assert not long, long


def test_the_measure_sees_a_long_function(tmp_path):
    src = tmp_path / "long.c"
    src.write_text("int f(void)\n{\n" + "    int x = 0;\n" * 85 + "    return 0;\n}\n")
    (t,) = functions([src])
    assert t["end"] - t["line"] + 1 == 89


def test_controller_and_plant_use_the_typed_frames_not_signal_names():
    for rel in ("firmware/app/varimp_ctrl.cpp", "sim_plant/bus/plant_loop.cpp"):
        text = (ROOT / rel).read_text()
        assert "varimp_frames.h" in text, rel
        assert not re.search(r"vi_dbc_(find_name|signal_index)", text), rel


def test_controller_parameters_are_declared_once():
    """One name per parameter: the configuration struct holds no defaults of its own (they are declared with
    the key, ctrl_config.cpp), and the modes take the step params straight from it instead of copying field by
    field (the only assignments from cfg in ctrl_modes.cpp are whole params structs or derived values)."""
    hpp = (ROOT / "firmware/app/ctrl_config.hpp").read_text()
    struct = hpp[hpp.index("struct CtrlConfig {"):hpp.index("};", hpp.index("struct CtrlConfig {"))]
    assert not re.search(r"=\s*[-0-9{\"]", struct), "a default in ctrl_config.hpp: declare it with its key"
    modes = (ROOT / "firmware/app/ctrl_modes.cpp").read_text()
    copies = re.findall(r"(\w+_p(?:\.\w+)+)\s*=\s*cfg\.(\w+)", modes)
    assert not copies, copies
    assert "c.door = cfg.door" in modes and "guided_p = cfg.guided" in modes and "c.task = cfg.task" in modes
    door_mode = (ROOT / "firmware/app/door_mode.c").read_text()  # the door mode takes them whole in turn
    assert "m->door_p = c->door" in door_mode and "m->task_p = c->task" in door_mode


def test_sources_cite_public_references_not_the_workspace():
    """A user has the repository, not the development workspace: no file points into ../shared."""
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    hits = [f for f in out if not f.startswith("tests/py/test_code_shape.py") and (ROOT / f).is_file()
            and "../shared/" in (ROOT / f).read_text(errors="replace")]
    assert not hits, hits
