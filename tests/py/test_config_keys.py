"""The controller's config keys and the plant's scene keys declared once (tools/varimp_tools/declared/
ctrl_config.toml and scene.toml): the build's generated key tables are what the declarations generate; each
program's --config-help / --scene-help lists exactly the declared keys, in order, with the declared default,
range or choices, unit and help; every shipped file passes the tools' check; the tools' check and the program
refuse the same bad files naming the same key; a malformed declaration is refused naming the key; and no key
table or default is typed anywhere else."""

import re
import subprocess
import tomllib

import pytest

from conftest import ROOT
from varimp_tools import config_keys

PROGRAM = {
    "ctrl_config": (ROOT / "build/bin/varimp_ctrl", "--config-help", "--config"),
    "scene": (ROOT / "build/bin/varimp_plant", "--scene-help", "--scene"),
}
GENERATED = {"ctrl_config": "build/gen/app/ctrl_config_keys.hpp", "scene": "build/gen/sim/scene_keys.hpp"}
WHICH = sorted(PROGRAM)


@pytest.mark.parametrize("which", WHICH)
def test_the_generated_key_table_is_the_build_s(which):
    assert (ROOT / GENERATED[which]).read_text() == config_keys.generate_cpp(which)


def parse_help(text):
    """[(table, name, value, lo, hi, choices, unit, help)] from a program's key help."""
    out, table, lines = [], None, text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("["):
            table = line[1:-1]
        elif line.startswith("  ") and not line.startswith("      "):
            name, rest = line[2:].split(" = ", 1)
            value, _, tail = rest.partition("   ")
            lo = hi = choices = None
            unit = tail
            if m := re.match(r"range \[([^,]+), ([^\]]+)\] ?(.*)", tail):
                lo, hi, unit = float(m[1]), float(m[2]), m[3]
            elif m := re.match(r"one of (\S+) ?(.*)", tail):
                choices, unit = m[1], m[2]
            value = tomllib.loads(f"x = {value}")["x"]
            out.append((table, name, value, lo, hi, choices, unit.strip(), lines[i + 1].strip()))
    return out


@pytest.mark.parametrize("which", WHICH)
def test_the_program_s_help_lists_exactly_the_declared_keys(which):
    program, flag, _ = PROGRAM[which]
    shown = parse_help(subprocess.run([str(program), flag], capture_output=True, text=True, check=True).stdout)
    declared = config_keys.keys(which)
    assert [(t, n) for t, n, *_ in shown] == [(k["table"], k["name"]) for k in declared]
    for (table, name, value, lo, hi, choices, unit, text), k in zip(shown, declared):
        where = f"{table}.{name}"
        n, default = k.get("n", 1), k["default"]
        if n > 1 and not k.get("each") and not isinstance(default, list):
            default = [default] * n
        assert value == default, where
        assert text == k["help"] and unit == k.get("unit", ""), where
        if k["type"] in ("real", "integer"):  # the help prints 6 significant digits
            assert lo == pytest.approx(k["min"], rel=1e-5) and hi == pytest.approx(k["max"], rel=1e-5), where
        if k["type"] == "choice":
            assert choices == "|".join(k["choices"]), where
    assert len(declared) > 60  # 71 controller keys, 64 scene keys


def shipped(which):
    if which == "scene":
        return sorted((ROOT / "sim_plant/scenes").glob("*.toml"))
    return sorted((ROOT / "firmware/app/configs").rglob("*.toml"))


@pytest.mark.parametrize("which", WHICH)
def test_every_shipped_file_passes_the_declaration(which):
    files = shipped(which)
    assert len(files) >= 3
    for path in files:
        config_keys.check(which, tomllib.loads(path.read_text()), str(path))


BAD = {
    "scene": [
        ('[scene]\nkind = "door"\n[door]\nradus_m = 0.3\n', "door.radus_m"),
        ('[scene]\nkind = "field"\n[fields]\nlevel = 1\n', "[fields]"),
        ("[human]\nperiod_s = 0.1\n", "human.period_s"),
        ('[human]\ntarget = "square"\n', "human.target"),
        ("[arm]\nq0_rad = [0, 0, 0]\n", "arm.q0_rad"),
        ("[human]\niterations = 2.5\n", "human.iterations"),
        ('[arm]\ngravity_compensation = "yes"\n', "arm.gravity_compensation"),
    ],
    "ctrl_config": [
        ("[guided]\nadaptive_A_f = -1\n", "guided.adaptive_A_f"),
        ('[controller]\nmode = "fly"\n', "controller.mode"),
        ("[door]\ncase = 4\n", "door.case"),
        ("[door]\nhinge_m = [0.4]\n", "door.hinge_m"),
        ('[door]\nmodel = ""\n', "door.model"),
        ("[cartesian]\nK_trans = 1\n", "cartesian.K_trans"),
    ],
}


@pytest.mark.parametrize("which,text,key", [(w, t, k) for w in WHICH for t, k in BAD[w]])
def test_the_tools_and_the_program_refuse_the_same_file_naming_the_same_key(which, text, key, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=re.escape(key)):
        config_keys.check(which, tomllib.loads(text), str(path))
    program, _, flag = PROGRAM[which]
    out = subprocess.run([str(program), flag, str(path), "--check"], capture_output=True, text=True, timeout=30)
    assert out.returncode != 0 and key in out.stderr and str(path) in out.stderr, out.stderr


def test_write_checks_first_and_writes_nothing_it_refuses(tmp_path):
    path = tmp_path / "scene.toml"
    with pytest.raises(ValueError, match="human.period_s"):
        config_keys.write("scene", path, {"human": {"period_s": 0.1}})
    assert not path.exists()
    config_keys.write("scene", path, {"scene": {"kind": "field"}, "field": {"level": 3}})
    assert tomllib.loads(path.read_text()) == {"scene": {"kind": "field"}, "field": {"level": 3}}
    assert config_keys.default("scene", "human", "period_s") == 8.0
    with pytest.raises(KeyError, match="human.nope"):
        config_keys.default("scene", "human", "nope")


HEAD = 'root = "Scene"\nheader = "scene.hpp"\nfunction = "scene_keys"\n'
MALFORMED = [
    ('[[key]]\ntable = "a"\nname = "x"\nfield = "x"\ntype = "real"\ndefault = 1.0\nhelp = "h"\n', "a.x.*min and max"),
    (
        '[[key]]\ntable = "a"\nname = "y"\nfield = "y"\ntype = "real"\ndefault = 5.0\nmin = 0\nmax = 1\nhelp = "h"\n',
        r"a.y.*default 5.0 is outside \[0, 1\]",
    ),
    ('[[key]]\ntable = "a"\nname = "z"\nfield = "z"\ntype = "float"\ndefault = 1.0\nhelp = "h"\n', "a.z.*type"),
    (
        '[[key]]\ntable = "a"\nname = "c"\nfield = "c"\ntype = "choice"\ndefault = "q"\nchoices = {p = "P"}\n'
        'help = "h"\n',
        "a.c.*default must be one of p",
    ),
    ('[[key]]\ntable = "a"\nname = "t"\nfield = "t"\ntype = "text"\ndefault = "x"\n', "a.t.*no help"),
]


@pytest.mark.parametrize("text,match", MALFORMED)
def test_a_malformed_declaration_is_refused_naming_the_key(text, match, tmp_path, monkeypatch):
    (tmp_path / "scene.toml").write_text(HEAD + text)
    monkeypatch.setattr(config_keys, "DECLARED", tmp_path)
    with pytest.raises(config_keys.DeclarationError, match=match):
        config_keys.keys("scene")


def test_a_key_declared_twice_is_refused(tmp_path, monkeypatch):
    key = '[[key]]\ntable = "a"\nname = "b"\nfield = "b"\ntype = "boolean"\ndefault = true\nhelp = "h"\n'
    (tmp_path / "scene.toml").write_text(HEAD + key + key)
    monkeypatch.setattr(config_keys, "DECLARED", tmp_path)
    with pytest.raises(config_keys.DeclarationError, match="a.b.*declared twice"):
        config_keys.keys("scene")


def struct_bodies(path):
    """The struct bodies of a header, comments removed."""
    return [re.sub(r"//[^\n]*", "", b) for b in re.findall(r"struct \w+ \{(.*?)\n\};", path.read_text(), re.S)]


def test_no_key_table_or_default_is_typed_outside_the_declaration():
    for reader in ("firmware/app/ctrl_config.cpp", "sim_plant/scene/scene.cpp"):
        text = (ROOT / reader).read_text()
        assert not re.search(r"\b(real|real_each|integer|choice|boolean|text)\(\"", text), reader
    # the scene's structs: no declared field carries an initialiser (its default is the declaration's)
    bodies = "".join(b for h in ("scene.hpp", "door.hpp") for b in struct_bodies(ROOT / "sim_plant/scene" / h))
    assert "double radius_m;" in bodies  # the structs were found
    for k in config_keys.keys("scene"):
        leaf = k["field"].split(".")[-1]
        assert not re.search(rf"\b{leaf}\s*(\[[^\]]*\])?\s*(=|\{{)", bodies), k["field"]
