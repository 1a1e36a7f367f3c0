"""varimp_ctrl's configuration: every key declared once; bad files refused naming file, line and key,
nothing on stdout; the resolved configuration round-trips through --check."""

import os
import pathlib
import subprocess

import pytest

from conftest import ROOT, assert_refused

CTRL = ROOT / "build" / "bin" / "varimp_ctrl"


def check(path):
    return subprocess.run([str(CTRL), "--config", str(path), "--check"], capture_output=True, text=True)


def test_help_lists_every_key():
    out = subprocess.run([str(CTRL), "--config-help"], capture_output=True, text=True, check=True).stdout
    for key in (
        'mode = "hold"',
        "case = 1",
        "model =",
        "max_error_m = 0.05",
        "tank_T_low_J = 0.2",
        "K_trans_N_m = 2000",
        'law = "off"',
        "M_kg = 5",
        "wrench_timeout_ms = 100",
        "deadline_us = 500",
    ):
        assert key in out, key
    assert "range [0.005, 0.5] m" in out


def test_round_trip(tmp_path):
    cfg = tmp_path / "door.toml"
    cfg.write_text('[controller]\nmode = "door"\n[door]\ncase = 2\nhinge_m = [0.5, 0.3]\nmodel = "m.gmr"\n')
    first = check(cfg)
    assert first.returncode == 0, first.stderr
    again = tmp_path / "again.toml"
    again.write_text(first.stdout)
    second = check(again)
    assert second.returncode == 0 and second.stdout == first.stdout
    assert 'mode = "door"' in first.stdout and "case = 2" in first.stdout and 'model = "m.gmr"' in first.stdout
    # paper 1's defaults: the GMR of the measured TCP position; K_c a full 3x3 (isotropic 200 N/m until a case sets it)
    assert 'gmr_input = "measured"' in first.stdout and "K_c_N_m = [200, 0, 0, 0, 200, 0, 0, 0, 200]" in first.stdout


def test_check_prints_valid_toml_for_any_path_and_integers_as_integers(tmp_path):
    import tomllib

    path = 'models/a "quoted" \\ name\twith tab.gmr'
    cfg = tmp_path / "odd.toml"
    cfg.write_text(
        "[door]\nmodel = " + '"' + path.replace("\\", "\\\\").replace('"', '\\"').replace("\t", "\\t") + '"\n'
    )
    first = check(cfg)
    assert first.returncode == 0, first.stderr
    parsed = tomllib.loads(first.stdout)  # valid TOML, the path back as it was
    assert parsed["door"]["model"] == path
    assert parsed["controller"]["max_invalid_states"] == 20 and isinstance(
        parsed["controller"]["max_invalid_states"], int
    )
    again = tmp_path / "again.toml"
    again.write_text(first.stdout)
    assert check(again).stdout == first.stdout


BAD = [
    ('[controller]\nmode = "fly"\n', "controller.mode: must be one of door|hold|guided|damping"),
    ('[controller]\nmood = "door"\n', ":2: unknown key controller.mood"),
    ("[door]\ncase = 4\n", "door.case: 4 is outside [1, 3]"),
    ("[door]\nmax_error_m = -1\n", "door.max_error_m: -1 is outside [0.005, 0.5] m"),
    ("[door]\nhinge_m = [0.5]\n", "door.hinge_m: must be an array of 2 numbers"),
    ("[door]\nmodel = 3\n", "door.model: must be a non-empty quoted string"),
    ("[door]\ncase3_cds = [1, 0.5, 0, 0, 1, 0, 0, 0, 1]\n", "door.case3_cds must be symmetric"),
    ("[door]\ntank_T0_J = 0.1\n", "door.tank_T_low_J < door.tank_T0_J"),
    ("[door]\nK_c_N_m = [100, 0, 0, 0, -5, 0, 0, 0, 100]\n", "door.K_c_N_m must be symmetric positive semi-definite"),
    ("[door]\nK_c_N_m = [100, 90, 0, 90, 80, 0, 0, 0, 100]\n", "door.K_c_N_m must be symmetric positive semi-definite"),
    ("[door]\nK_c_N_m = [100, 1, 0, 0, 80, 0, 0, 0, 100]\n", "door.K_c_N_m must be symmetric positive semi-definite"),
    ("[door]\nK_c_N_m = 200\n", "door.K_c_N_m: must be an array of 9 numbers"),
    ('[door]\ngmr_input = "planned"\n', "door.gmr_input: must be one of measured|desired"),
    ('[guided]\nlaw = "magic"\n', "guided.law: must be one of off|velocity|adaptive|ilc"),
    ("[wheels]\nn = 4\n", ":1: unknown table [wheels]"),
    ("[controller\n", ":1:"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[m for _, m in BAD])
def test_bad_configs_are_refused(text, message, tmp_path):
    assert_refused(check, tmp_path / "bad.toml", text, message)


def test_bad_model_stops_the_start(tmp_path):
    """The model file loads before the bus opens: a missing or corrupt one is named, exit 1."""
    cfg = tmp_path / "door.toml"
    for name, content in (("none.gmr", None), ("bad.gmr", "varimp-gmr 1\ngarbage\n")):
        model = tmp_path / name
        if content is not None:
            model.write_text(content)
        cfg.write_text(f'[controller]\nmode = "door"\n[door]\nmodel = "{model}"\n')
        out = subprocess.run(
            [str(CTRL), "--config", str(cfg), "--can", "udpmc", "--no-lcm"], capture_output=True, text=True, timeout=10
        )
        assert out.returncode == 1 and "door.model: " in out.stderr and name in out.stderr, out.stderr


def test_a_foreign_shm_segment_or_a_bad_name_stops_the_start_naming_it():
    """--can shm:NAME on a file in /dev/shm that is no varimp ring (another program's, an older build's):
    the controller names the file and what to do, exit 1; a NAME with a slash is a bad URI, exit 2."""
    name = f"pytest-foreign-{os.getpid()}"
    segment = pathlib.Path("/dev/shm") / f"varimp-can-{name}"
    segment.write_bytes(b"not a ring")
    try:
        out = subprocess.run(
            [str(CTRL), "--can", f"shm:{name}", "--no-lcm"], capture_output=True, text=True, timeout=10
        )
    finally:
        segment.unlink()
    assert out.returncode == 1
    assert f"cannot open --can shm:{name}: {segment} is no varimp CAN ring of this layout" in out.stderr
    assert "remove it or choose another NAME" in out.stderr
    out = subprocess.run([str(CTRL), "--can", "shm:a/b", "--no-lcm"], capture_output=True, text=True, timeout=10)
    assert out.returncode == 2 and "unknown URI form" in out.stderr and "shm:NAME" in out.stderr


@pytest.mark.skipif(os.geteuid() != 0, reason="a private mount namespace needs root")
def test_a_host_without_dev_shm_is_named_as_the_cause():
    """shm:NAME needs a tmpfs at /dev/shm (a UML guest or a minimal container may have none): the controller says
    so and what to do, exit 1, instead of a bare "No such file or directory". An empty /dev in a private mount
    namespace (unshare -m) stands for such a host; nothing outside the namespace changes."""
    script = f'mount -t tmpfs varimp-test /dev && exec "{CTRL}" --can shm:nodevshm --no-lcm'
    out = subprocess.run(
        ["unshare", "-m", "--propagation", "private", "sh", "-c", script], capture_output=True, text=True, timeout=10
    )
    assert out.returncode == 1, out.stderr
    assert "cannot open --can shm:nodevshm: this host has no /dev/shm" in out.stderr, out.stderr
    assert "use a udpmc: or socketcan: bus" in out.stderr


# Paper 2's parameters as its text states them, per experiment (Sections V-A, V-B, VI-A, VI-B), and what the
# experiment configs (firmware/app/configs/paper2/) use where they differ (the table in firmware/laws/guided_laws.h)
PAPER2_VELOCITY = {
    "field_nonrep": (500, 3, 50),
    "field_rep": (500, 2, 100),
    "carving": (200, 10, 20),
    "grinding": (200, 5, 10),
}
PAPER2_LEARNING = {
    # set: (law, {key: value used}); VI-A's and VI-B's values for the Panda, exactly, except A_p (350 diverges)
    "field_nonrep": (
        "adaptive",
        {"adaptive_K_e_Ns_m": 150, "adaptive_A_f": 1000, "adaptive_A_d": 1000, "adaptive_A_c": 1000},
    ),
    "carving": (
        "adaptive",
        {"adaptive_K_e_Ns_m": 150, "adaptive_A_f": 1000, "adaptive_A_d": 1000, "adaptive_A_c": 1000},
    ),
    "field_rep": (
        "ilc",
        {
            "ilc_K_e_Ns_m": 200,
            "ilc_A": 100,
            "ilc_A_v": 100,
            "ilc_A_p": 3.5,
            "ilc_eta_m_s": 0.001,
            "ilc_mu_m_s": 0.005,
            "ilc_T_bar_s": 24,
        },
    ),
    "grinding": (
        "ilc",
        {
            "ilc_K_e_Ns_m": 200,
            "ilc_A": 100,
            "ilc_A_v": 100,
            "ilc_A_p": 3.5,
            "ilc_eta_m_s": 0.001,
            "ilc_mu_m_s": 0.005,
            "ilc_T_bar_s": 8,
        },
    ),
}


@pytest.mark.parametrize("name", sorted(PAPER2_VELOCITY))
def test_each_experiment_runs_the_papers_parameters(name):
    """--check of each experiment's velocity config prints the paper's a, b, c for that experiment (eq. 24, per axis);
    the learning config the values of the table; every config of the set is the transparent base along x and y."""
    import tomllib

    configs = ROOT / "firmware" / "app" / "configs" / "paper2"
    a, b, c = PAPER2_VELOCITY[name]
    p = check(configs / f"{name}_velocity.toml")
    assert p.returncode == 0, p.stderr
    g = tomllib.loads(p.stdout)["guided"]
    assert g["law"] == "velocity"
    assert (g["velocity_a_Ns_m"], g["velocity_b_s_m"], g["velocity_c_Ns_m"]) == (a, b, c)
    law, values = PAPER2_LEARNING[name]
    g = tomllib.loads(check(configs / f"{name}_{law}.toml").stdout)["guided"]
    assert g["law"] == law and {k: g[k] for k in values} == values
    for law in ("off", "velocity", law):
        g = tomllib.loads(check(configs / f"{name}_{law}.toml").stdout)["guided"]
        assert (g["base"], g["inertia"], g["law_axes"], g["B_Ns_m"], g["D_transparent_Ns_m"]) == (
            "transparent",
            "arm",
            "xy",
            5,
            5,
        )
