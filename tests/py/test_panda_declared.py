"""The Panda's limits declared once (tools/varimp_tools/declared/panda.toml): the URDF the plant builds its arm
from carries the same <limit> tags, the build's generated header is what the declaration generates now, and no
source outside the declaration types the torque limits, the rate limit or the control period again."""

import pathlib
import re
import xml.etree.ElementTree as ET

import numpy as np

from varimp_tools import panda, run_validity

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "sim_plant" / "models" / "panda.urdf"


def urdf_limits():
    joints = [j for j in ET.parse(URDF).getroot().iter("joint") if j.get("type") == "revolute"]
    limits = [j.find("limit") for j in joints]
    return {k: np.array([float(lim.get(k)) for lim in limits]) for k in ("lower", "upper", "effort", "velocity")}


def test_the_urdf_limits_are_the_declared_ones():
    u = urdf_limits()
    assert len(u["lower"]) == panda.DOF == 7
    np.testing.assert_array_equal(u["lower"], panda.Q_MIN_RAD)
    np.testing.assert_array_equal(u["upper"], panda.Q_MAX_RAD)
    np.testing.assert_array_equal(u["effort"], panda.TAU_MAX_NM)
    np.testing.assert_array_equal(u["velocity"], panda.DQ_MAX_RAD_S)


def test_the_check_sees_a_urdf_that_differs(tmp_path):
    text = URDF.read_text().replace('effort="12" velocity="2.61"/>', 'effort="13" velocity="2.61"/>', 1)
    assert text != URDF.read_text()
    bad = tmp_path / "panda.urdf"
    bad.write_text(text)
    efforts = [
        float(j.find("limit").get("effort"))
        for j in ET.parse(bad).getroot().iter("joint")
        if j.get("type") == "revolute"
    ]
    assert not np.array_equal(efforts, panda.TAU_MAX_NM)


def test_the_generated_header_is_the_build_s_and_the_tools_read_the_same():
    assert (ROOT / "build/gen/robot/panda_declared.h").read_text() == panda.generate_c()
    np.testing.assert_array_equal(run_validity.DQ_MAX_RAD_S, panda.DQ_MAX_RAD_S)


def sources(*folders, exts=(".c", ".h", ".cpp", ".hpp", ".py")):
    return [p for f in folders for p in (ROOT / f).rglob("*") if p.suffix in exts and "__pycache__" not in p.parts]


def test_limits_and_the_period_are_typed_nowhere_else():
    """87 / 12 Nm, 1000 Nm/s and the 1e-3 s control period: in the declaration only (the URDF is checked above)."""
    torque = re.compile(r"\{\s*87(\.0*)?\s*,\s*87(\.0*)?\s*,\s*87(\.0*)?\s*,\s*87(\.0*)?\s*,\s*12")
    rate = re.compile(r"\b1000(\.0*)?\b\s*;.*(rate|Nm/s)|rate_max_Nm_s\s*=\s*1000")
    period = re.compile(r"(dt_s\w*\s*=\s*1e-3|1e-3\s*\)\s*;|\(\s*1e-3\s*,|/\s*1e-3\b|STEP_S\s+1e-3)")
    found = []
    for p in sources("firmware", "sim_plant", "tools/varimp_tools"):
        for n, line in enumerate(p.read_text(errors="replace").splitlines(), 1):
            if torque.search(line) or rate.search(line) or (p.parts[-3:-1] != ("tests",) and period.search(line)):
                found.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, found


def test_the_scan_sees_a_typed_limit(tmp_path):
    period = re.compile(r"(dt_s\w*\s*=\s*1e-3|1e-3\s*\)\s*;|\(\s*1e-3\s*,|/\s*1e-3\b|STEP_S\s+1e-3)")
    assert period.search("    c.dt_s = 1e-3;") and period.search("vi_output_chain_panda(&p, 1e-3);")
    assert not period.search("    valid_s = 1e-3 * msg.valid_for_ms;")  # a unit conversion, not the period
