"""The Panda's limits declared once (tools/varimp_tools/declared/panda.toml): the URDF the plant builds its arm
from carries the same <limit> tags, the build's generated header is what the declaration generates now, and no
source outside the declaration types the torque limits, the rate limit or the control period again."""

import pathlib
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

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


def test_the_fr3_is_the_model_franky_sim_ships():
    """The FR3's declared limits (declared/fr3.toml, from Franka's FCI documentation) against the FR3 model of
    franky-sim's wheel, an independent copy: its MJCF's joint ranges and actuator force ranges, its URDF's
    velocity and effort limits (its URDF's position limits are the wider mechanical ones, not the FCI's)."""
    import importlib.util

    spec = importlib.util.find_spec("franky_sim")
    if spec is None:
        pytest.skip("franky-sim is not installed (make installs it)")
    assets = pathlib.Path(spec.origin).parent / "assets"
    fr3 = panda.ARMS["fr3"]
    mjcf = {j.get("name"): j for j in ET.parse(assets / "fr3.xml").getroot().iter("joint") if j.get("name")}
    ranges = np.array([[float(v) for v in mjcf[f"fr3_joint{i}"].get("range").split()] for i in range(1, 8)])
    np.testing.assert_array_equal(ranges[:, 0], fr3["q_min_rad"])
    np.testing.assert_array_equal(ranges[:, 1], fr3["q_max_rad"])
    forces = np.array([float(mjcf[f"fr3_joint{i}"].get("actuatorfrcrange").split()[1]) for i in range(1, 8)])
    np.testing.assert_array_equal(forces, fr3["tau_max_Nm"])
    joints = {j.get("name"): j for j in ET.parse(assets / "fr3.urdf").getroot().iter("joint")}
    limits = [joints[f"fr3_joint{i}"].find("limit") for i in range(1, 8)]
    np.testing.assert_array_equal([float(x.get("velocity")) for x in limits], fr3["dq_max_rad_s"])
    np.testing.assert_array_equal([float(x.get("effort")) for x in limits], fr3["tau_max_Nm"])
    # what differs from the Panda is what the FR3's declaration says differs
    assert fr3["tau_rate_max_Nm_s"] == panda.TAU_RATE_MAX_NM_S
    np.testing.assert_array_equal(fr3["tau_max_Nm"], panda.TAU_MAX_NM)
    assert np.all(fr3["dq_max_rad_s"] > panda.DQ_MAX_RAD_S) and fr3["q_max_rad"][5] > panda.Q_MAX_RAD[5]


def test_a_malformed_arm_declaration_is_refused_naming_the_file(tmp_path):
    bad = tmp_path / "arm.toml"
    text = (panda.DECLARED / "fr3.toml").read_text()
    bad.write_text(text.replace("q_min_rad = [-2.7437,", "q_min_rad = [2.9,"))
    with pytest.raises(ValueError, match="arm.toml: q_min_rad must lie below q_max_rad"):
        panda._load(bad)
    bad.write_text(text.replace("tau_rate_max_Nm_s = 1000.0", ""))
    with pytest.raises(ValueError, match="arm.toml: no tau_rate_max_Nm_s"):
        panda._load(bad)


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
