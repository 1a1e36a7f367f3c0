"""The shape the glue must keep (issue "Glue as thin as the laws"): no function in firmware/app/ or sim_plant/
longer than 80 lines by ctags' start and end lines, so a program's main reads like a table of contents and
the loop bodies are named functions; and the bus glue comes from the DBC's generated typed frames, not from
signal names looked up as strings. In tools/ (issue "Every claim of both papers as a tested object"): no module over
300 lines, no function over 80 (by the ast's line numbers) and no import cycle among varimp_tools' modules."""

import ast
import json
import pathlib
import re
import shutil
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]
MAX_LINES = 80
MAX_MODULE_LINES = 300
TOOLS = ROOT / "tools" / "varimp_tools"


def functions(paths):
    out = subprocess.run(
        ["ctags", "--output-format=json", "--fields=+ne", "--kinds-C=f", "--kinds-C++=f", "-f", "-", *map(str, paths)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def glue_sources():
    return sorted(
        p
        for d in ("firmware/app", "firmware/core", "sim_plant")
        for p in (ROOT / d).rglob("*")
        if p.suffix in (".c", ".cpp", ".h", ".hpp")
    )


def test_no_function_in_the_programs_is_longer_than_80_lines():
    assert shutil.which("ctags"), "universal-ctags is missing (tools/install-deps.sh installs it)"
    tags = functions(glue_sources())
    assert len(tags) > 100 and any(t["name"] == "main" for t in tags)  # ctags read them all
    long = sorted(
        (t["end"] - t["line"] + 1, f"{pathlib.Path(t['path']).relative_to(ROOT)}:{t['line']} {t['name']}")
        for t in tags
        if "end" in t and t["end"] - t["line"] + 1 > MAX_LINES
    )
    assert not long, long


def test_the_measure_sees_a_long_function(tmp_path):
    src = tmp_path / "long.c"
    src.write_text("int f(void)\n{\n" + "    int x = 0;\n" * 85 + "    return 0;\n}\n")
    (t,) = functions([src])
    assert t["end"] - t["line"] + 1 == 89


def test_controller_and_plant_use_the_typed_frames_not_signal_names():
    for rel in ("firmware/core/ctrl_node.h", "sim_plant/bus/plant_node.h", "sim_plant/bus/plant_io.hpp"):
        assert "varimp_frames.h" in (ROOT / rel).read_text(), rel
    for rel in (
        "firmware/app/varimp_ctrl.cpp",
        "firmware/core/ctrl_node.c",
        "sim_plant/bus/plant_loop.cpp",
        "sim_plant/bus/plant_node.c",
        "sim_plant/bus/plant_io.cpp",
    ):
        assert not re.search(r"vi_dbc_(find_name|signal_index)", (ROOT / rel).read_text()), rel


def test_controller_parameters_are_declared_once():
    """One name per parameter: the configuration struct holds no defaults of its own (they are declared with
    the key, ctrl_config.cpp), and the modes take the step params straight from it instead of copying field by
    field (the only assignments from cfg in ctrl_modes.cpp are whole params structs or derived values)."""
    hpp = (ROOT / "firmware/app/ctrl_config.hpp").read_text()
    struct = hpp[hpp.index("struct CtrlConfig {") : hpp.index("};", hpp.index("struct CtrlConfig {"))]
    assert not re.search(r"=\s*[-0-9{\"]", struct), "a default in ctrl_config.hpp: declare it with its key"
    modes = (ROOT / "firmware/app/ctrl_modes.cpp").read_text()
    copies = re.findall(r"(\w+_p(?:\.\w+)+)\s*=\s*cfg\.(\w+)", modes)
    assert not copies, copies
    assert "c.door = cfg.door" in modes and "guided_p = cfg.guided" in modes and "c.task = cfg.task" in modes
    door_mode = (ROOT / "firmware/core/door_mode.c").read_text()  # the door mode takes them whole in turn
    assert "m->door_p = c->door" in door_mode and "m->task_p = c->task" in door_mode


def test_sources_cite_public_references_not_the_workspace():
    """A user has the repository, not the development workspace: no file points into ../shared."""
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    hits = [
        f
        for f in out
        if not f.startswith("tests/py/test_code_shape.py")
        and (ROOT / f).is_file()
        and "../shared/" in (ROOT / f).read_text(errors="replace")
    ]
    assert not hits, hits


def python_functions(path):
    """(lines, "file:line name") of every function and method in a Python file, decorators included."""
    tree = ast.parse(path.read_text(), str(path))
    return [
        (n.end_lineno - min([n.lineno] + [d.lineno for d in n.decorator_list]) + 1, f"{path.name}:{n.lineno} {n.name}")
        for n in ast.walk(tree)
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
    ]


def imports(path, package, root):
    """The package's modules a module imports, at its top or inside a function (relative imports resolved)."""
    here = ".".join(path.relative_to(root).with_suffix("").parts)
    parent = here.rsplit(".", 1)[0] if path.name != "__init__.py" else here
    out = set()
    for n in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(n, ast.Import):
            out |= {a.name for a in n.names}
        elif isinstance(n, ast.ImportFrom):
            base = n.module or ""
            if n.level:
                base = ".".join(parent.split(".")[: len(parent.split(".")) - n.level + 1] + ([base] if base else []))
            out |= {base} | {f"{base}.{a.name}" for a in n.names}
    return {m for m in out if m == package or m.startswith(package + ".")}


def module_graph(package_dir):
    """{module: the package's modules it imports} over every .py file of a package."""
    root = package_dir.parent
    mods = {".".join(p.relative_to(root).with_suffix("").parts): p for p in package_dir.rglob("*.py")}
    names = {m[: -len(".__init__")] if m.endswith(".__init__") else m: p for m, p in mods.items()}
    return {m: {i for i in imports(p, package_dir.name, root) if i in names and i != m} for m, p in names.items()}


def cycle(graph):
    """One import cycle as a list of modules, or None (depth-first search)."""
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == "open":
                return stack[stack.index(n) :] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        stack.pop()
        state[m] = "done"
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_no_tools_module_is_longer_than_300_lines_nor_a_function_than_80():
    files = sorted(TOOLS.rglob("*.py"))
    assert len(files) > 30
    big = [
        (len(p.read_text().splitlines()), str(p.relative_to(ROOT)))
        for p in files
        if len(p.read_text().splitlines()) > MAX_MODULE_LINES
    ]
    assert not big, big
    long = sorted(f for p in files for f in python_functions(p) if f[0] > MAX_LINES)
    assert not long, long


def test_the_tools_import_no_cycle():
    graph = module_graph(TOOLS)
    assert "varimp_tools.experiments.guided_plan" in graph["varimp_tools.sweep"]  # the graph sees the imports
    assert cycle(graph) is None, cycle(graph)


def test_the_python_measures_see_a_long_function_and_a_cycle(tmp_path):
    src = tmp_path / "long.py"
    src.write_text("def f():\n" + "    x = 0\n" * 80 + "    return x\n")
    assert python_functions(src) == [(82, "long.py:1 f")]
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg.sub import b\n")
    (pkg / "sub" / "b.py").write_text("def g():\n    from .. import c\n")  # a nested, relative import
    (pkg / "c.py").write_text("import pkg.a\n")
    assert cycle(module_graph(pkg)) == ["pkg.a", "pkg.sub.b", "pkg.c", "pkg.a"]
    (pkg / "c.py").write_text("import os\n")
    assert cycle(module_graph(pkg)) is None


def test_both_papers_experiments_have_the_same_stages():
    """experiments/<x>_<stage>.py for x = guided, door, each with the stage's entry points (experiments.STAGES)."""
    import importlib

    from varimp_tools import experiments

    for paper in ("guided", "door"):
        for stage, names in experiments.STAGES.items():
            module = importlib.import_module(f"varimp_tools.experiments.{paper}_{stage}")
            names = (names,) if isinstance(names, str) else names
            assert any(callable(getattr(module, n, None)) for n in names), (paper, stage, names)


def test_the_tree_shows_the_boundary_between_pure_steps_and_programs():
    """firmware/core holds the pure steps (the *_CORE lists of sources.cmake, and the node): no file of theirs
    reaches for the operating system (stdio, heap, sockets, the clock, the CAN link); firmware/app holds the
    programs and their hosted glue, none of it in a *_CORE list. The two programs stay short: read -> node ->
    write."""
    lists = (ROOT / "firmware" / "sources.cmake").read_text()
    core_listed = set(re.findall(r"\$\{_vf\}/core/(\w+\.c)", lists))
    core_files = {p.name for p in (ROOT / "firmware" / "core").glob("*.c")}
    assert core_files and core_listed == core_files, (core_files, core_listed)
    for name in re.findall(r"set\((VARIMP_\w+_CORE) ([^)]*)\)", lists):
        assert "/app/" not in name[1], name
    hosted = re.compile(r'#include [<"](stdio\.h|stdlib\.h|malloc\.h|time\.h|unistd\.h|sys/|io/|common/vi_realtime\.h)')
    for p in (ROOT / "firmware" / "core").glob("*.[ch]"):
        assert not hosted.search(p.read_text()), p.name
        assert not re.search(r"\b(malloc|calloc|free|printf|fprintf)\s*\(", p.read_text()), p.name
    for program, most in (("firmware/app/varimp_ctrl.cpp", 200), ("sim_plant/bus/plant_loop.cpp", 200)):
        assert len((ROOT / program).read_text().splitlines()) <= most, program
