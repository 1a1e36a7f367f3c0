"""varimp_plant's own parameters declared once (tools/varimp_tools/declared/plant.toml): the build's generated
header is what the declaration generates, --help lists every declared flag with its unit, range and default,
each flag refuses a value outside its range naming the flag, and a malformed declaration is refused naming the
parameter."""

import subprocess

import pytest

from conftest import ROOT
from varimp_tools import plant_params

PLANT = ROOT / "build" / "bin" / "varimp_plant"


def test_the_generated_header_is_the_build_s():
    assert (ROOT / "build/gen/sim/plant_params.h").read_text() == plant_params.generate_c()


def test_help_lists_every_declared_flag_with_its_range_and_default():
    text = subprocess.run([str(PLANT), "--help"], capture_output=True, text=True).stdout
    params = plant_params.params()
    assert [p["name"] for p in params] == [
        "watchdog_ms",
        "lockstep_wait_ms",
        "startup_wait_s",
        "pace",
        "state_delay_ms",
    ]
    for p in params:
        assert f"--{p['flag']}" in text and p["help"] in text, p["flag"]
        tail = f"unset: {p['unset']}" if "unset" in p else f"default {p['default']:g}"
        assert f"[{p['unit']}] {p['min']:g} .. {p['max']:g}, {tail}" in text, p["flag"]
    assert plant_params.DEFAULTS["watchdog_ms"] == 3.0 and plant_params.DEFAULTS["pace"] == -1.0


@pytest.mark.parametrize("p", plant_params.params(), ids=lambda p: p["flag"])
def test_each_flag_refuses_a_value_outside_its_range(p):
    for bad in (p["min"] - 1.0, p["max"] * 2.0, "nan"):
        out = subprocess.run(
            [str(PLANT), "--can", "shm:noparam", "--lockstep", f"--{p['flag']}", str(bad)],
            capture_output=True,
            text=True,
            timeout=10,
        )
        assert (
            out.returncode == 2 and f"--{p['flag']} must be a number in [{p['min']:g}, {p['max']:g}]" in out.stderr
        ), (bad, out.stderr)


def test_a_malformed_declaration_is_refused_naming_the_parameter(tmp_path, monkeypatch):
    bad = tmp_path / "plant.toml"
    bad.write_text('[[param]]\nname = "x"\nflag = "x"\ndefault = -1.0\nmin = 0.0\nmax = 1.0\nunit = "s"\nhelp = "h"\n')
    monkeypatch.setattr(plant_params, "DECLARATION", bad)
    with pytest.raises(ValueError, match="x: a default outside"):
        plant_params.params()
    bad.write_text('[[param]]\nname = "y"\nflag = "y"\nmin = 0.0\nmax = 1.0\nunit = "s"\nhelp = "h"\n')
    with pytest.raises(ValueError, match="parameter y has no default"):
        plant_params.params()
