"""The plant's scenes: the TOML scene files (every shipped file loads and round-trips; bad files are
refused naming the key), and each scene law against an independent numpy implementation written from
the papers: paper 2's virtual fields (Section V, levels of V-C), the carving and grinding contact, the
human operator of eq. 2 with its paths and pass timing, and the joint friction models."""
import subprocess

import numpy as np
import pytest

from conftest import ROOT, assert_refused
from scene_reference import contact, paper2_field, path, schedule, surface

URDF = ROOT / "sim_plant" / "models" / "panda.urdf"
PROBE = ROOT / "build" / "tests" / "plant_probe"
PLANT = ROOT / "build" / "bin" / "varimp_plant"
SCENES = sorted((ROOT / "sim_plant" / "scenes").glob("*.toml"))


def probe(scene_text, lines, tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(scene_text)
    p = subprocess.run([str(PROBE), str(URDF)], input=f"scene {path}\n" + "".join(lines), capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    out = p.stdout.splitlines()
    assert out[0] == "ok"
    return [np.array([float(v) for v in line.split()]) for line in out[1:]]


def fmt(*arrays):
    return " ".join(repr(float(v)) for a in arrays for v in np.atleast_1d(a))


def check(path):
    return subprocess.run([str(PLANT), "--scene", str(path), "--check"], capture_output=True, text=True)


# ---- scene files ----

@pytest.mark.parametrize("path", SCENES, ids=[p.name for p in SCENES])
def test_shipped_scenes_load_and_round_trip(path, tmp_path):
    first = check(path)
    assert first.returncode == 0, first.stderr
    again = tmp_path / "resolved.toml"
    again.write_text(first.stdout)
    second = check(again)
    assert second.returncode == 0, second.stderr
    assert second.stdout == first.stdout


def test_scene_help_lists_every_key_with_unit_and_range():
    out = subprocess.run([str(PLANT), "--scene-help"], capture_output=True, text=True, check=True).stdout
    for key in ("kind =", "duration_s = 10", "q0_rad =", "radius_m = 0.3", "torque_Nm =", "level = 0",
                "stiffness_N_m = 20000", "K_h_N_m = 300", "target = \"circle\"", "phi2_s_rad ="):
        assert key in out
    assert "range [0.05, 2] m" in out and "one of circle|eight|arc" in out


BAD = [
    ("[scene]\nkind = \"door\"\n[door]\nradus_m = 0.3\n", ":4: unknown key door.radus_m"),
    ("[scene]\nkind = \"door\"\n[doors]\nradius_m = 0.3\n", ":3: unknown table [doors]"),
    ("[scene]\nkind = \"door\"\n[door]\nradius_m = \"wide\"\n", ":4: door.radius_m: must be a number"),
    ("[scene]\nkind = \"door\"\n[door]\nradius_m = 3.0\n", "door.radius_m: 3 is outside [0.05, 2] m"),
    ("[scene]\nkind = \"door\"\n[door]\nhinge_offset_m = [0.1]\n", "door.hinge_offset_m: must be an array of 2 numbers"),
    ("[scene]\nkind = \"door\"\n[door]\nhinge_offset_m = [0.1, \"x\"]\n", "door.hinge_offset_m[1]: must be a number"),
    ("[scene]\nkind = \"door\"\n[door]\nhinge_offset_m = [0.1, 0.9]\n", "door.hinge_offset_m: [1] = 0.9 is outside [-0.5, 0.5] m"),
    ("[scene]\nkind = \"room\"\n", "scene.kind: must be one of free|door|field|carving|grinding"),
    ("[scene]\nkind = \"door\"\nduration_s = nan\n", "scene.duration_s: nan is outside"),
    ("[scene]\nkind = \"field\"\n[field]\nlevel = 6\n", "field.level: 6 is outside [0, 5]"),
    ("[scene]\nkind = \"field\"\n[field]\nlevel = 2.5\n", "field.level: must be an integer"),
    ("[scene]\nkind = \"field\"\n[door]\nradius_m = 0.3\n", "table [door] does not apply to scene.kind = \"field\""),
    ("[scene]\nkind = \"door\n", ":2:"),                                   # malformed TOML: line and column
    ("kind = \"door\"\n", "'kind' must be inside a table"),
    ("[arm]\ngravity_compensation = 1\n", "arm.gravity_compensation: must be true or false"),
    ("[arm]\nq0_rad = [0, 0, 0, 0, 0, 0]\n", "arm.q0_rad: must be an array of 7 numbers"),
    ("[friction]\nmodel = \"identified\"\n", "friction.phi2_s_rad and friction.phi3_rad_s are required"),
    ("[friction]\nviscous_Nms_rad = [1, 1, 1, 1, 1, 1, 20]\n", "friction.viscous_Nms_rad: [6] = 20 is outside [0, 10]"),
    ("[scene]\nkind = \"door\"\n[door.intervention]\nstart_s = 5\nend_s = 4\n", "door.intervention.end_s is before"),
    ("[scene]\nkind = \"grinding\"\n[contact]\ncurvature_radius_m = 0.1\n[human]\nsource = \"model\"\nsize_m = 0.2\n",
     "human.size_m must be smaller than contact.curvature_radius_m"),
    ("[scene]\nkind = \"carving\"\n[contact]\ntool_frequency_Hz = 400\n", "contact.tool_frequency_Hz: 400 is outside [0, 250] Hz"),
    ("[human]\nsource = \"model\"\ntarget = \"square\"\n", "human.target: must be one of circle|eight|arc"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[m for _, m in BAD])
def test_bad_scene_files_are_refused_naming_the_key(text, message, tmp_path):
    assert_refused(check, tmp_path / "bad.toml", text, message)


def test_missing_scene_file_is_named(tmp_path):
    out = check(tmp_path / "nope.toml")
    assert out.returncode == 1 and "nope.toml: cannot open the file" in out.stderr


# ---- virtual fields (paper 2, Section V) ----

@pytest.mark.parametrize("kind", ["linear", "periodic"])
@pytest.mark.parametrize("level", [0, 1, 3, 5])
def test_virtual_fields_match_paper2(kind, level, tmp_path):
    text = f"[scene]\nkind = \"field\"\n[field]\nkind = \"{kind}\"\nlevel = {level}\n"
    if kind == "periodic" and level == 0:   # Section V-B's coefficients, written out
        text += "k_N_m = [28, 28]\nwk_rad_m = [160, 240]\nb_Ns_m = [4, 4]\nwb_rad_m = [80, 40]\n"
    rng = np.random.default_rng(level)
    xs, vs = rng.uniform(-0.12, 0.12, (200, 3)), rng.uniform(-0.3, 0.3, (200, 3))
    out = probe(text, [f"field {fmt(x, v)}\n" for x, v in zip(xs, vs)], tmp_path)
    for x, v, d in zip(xs, vs, out):
        ref = paper2_field(kind, level, x, v)
        assert d == pytest.approx(ref, rel=1e-12, abs=1e-12)


# ---- contact (carving, grinding) ----

@pytest.mark.parametrize("kind", ["carving", "grinding"])
def test_contact_matches_the_documented_model(kind, tmp_path):
    c = dict(k=2e4, c=50.0, drag=20.0, mu=0.3, eps=1e-3, offset=0.001, R=0.3, rough=5e-4, lam=0.01, A=1.5, f=40.0)
    text = (f"[scene]\nkind = \"{kind}\"\n[contact]\nstiffness_N_m = {c['k']}\ndamping_Ns_m = {c['c']}\n"
            f"drag_Ns_m = {c['drag']}\nmu = {c['mu']}\nv_eps_m_s = {c['eps']}\noffset_m = {c['offset']}\n"
            f"curvature_radius_m = {c['R']}\nroughness_m = {c['rough']}\nroughness_wavelength_m = {c['lam']}\n"
            f"tool_amplitude_N = {c['A']}\ntool_frequency_Hz = {c['f']}\n")
    rng = np.random.default_rng(3)
    xs = np.column_stack([rng.uniform(-0.1, 0.1, 300), rng.uniform(-0.1, 0.1, 300), rng.uniform(-0.03, 0.004, 300)])
    vs, ts = rng.uniform(-0.2, 0.2, (300, 3)), rng.uniform(0, 10, 300)
    out = probe(text, [f"contact {fmt(x, v, t)}\n" for x, v, t in zip(xs, vs, ts)], tmp_path)
    touching = 0
    for x, v, t, got in zip(xs, vs, ts, out):
        F, depth = contact(c, kind == "grinding", x, v, t)
        assert got[3] == pytest.approx(depth, rel=1e-12, abs=1e-15)
        assert got[:3] == pytest.approx(F, rel=1e-10, abs=1e-10)
        touching += depth > 0
    assert 50 < touching < 290       # both sides of the surface were probed


def test_contact_by_hand(tmp_path):
    # a flat board 1 mm above the tool, tool at rest, no vibration: F = k * 1 mm straight up
    text = "[scene]\nkind = \"carving\"\n[contact]\nstiffness_N_m = 20000\noffset_m = 0.001\ntool_amplitude_N = 0\n"
    (at_rest, above, sliding) = probe(text, ["contact 0 0 0 0 0 0 0\n", "contact 0 0 0.002 0 0 0 0\n",
                                             "contact 0 0 0 0.1 0 0 0\n"], tmp_path)
    assert at_rest == pytest.approx([0, 0, 20.0, 0.001], abs=1e-12)
    assert above == pytest.approx([0, 0, 0, -0.001], abs=1e-12)
    # sliding along +x at 0.1 m/s: drag 20 Ns/m * 0.1 + Coulomb 0.3 * 20 N (smoothing: 0.1 / sqrt(0.1^2 + 1e-6))
    assert sliding[0] == pytest.approx(-(2.0 + 6.0 * 0.1 / np.sqrt(0.01 + 1e-6)), rel=1e-12)
    assert sliding[2] == pytest.approx(20.0, rel=1e-12)


# ---- the human operator (paper 2, eq. 2) ----

@pytest.mark.parametrize("shape", ["circle", "eight", "arc"])
def test_human_operator_follows_its_path_with_eq2(shape, tmp_path):
    K_h, K_hv, M_h, B_h, R, span, T, start, pause = 250.0, 25.0, 2.5, 6.0, 0.07, 1.7, 4.0, 0.5, 0.8
    text = (f"[human]\nsource = \"model\"\ntarget = \"{shape}\"\nK_h_N_m = {K_h}\nK_hv_Ns_m = {K_hv}\nM_h_kg = {M_h}\n"
            f"B_h_Ns_m = {B_h}\nsize_m = {R}\narc_span_rad = {span}\nperiod_s = {T}\niterations = 3\n"
            f"timing_variation = 0.1\npause_s = {pause}\nstart_s = {start}\nseed = 11\n")
    (passes,) = probe(text, ["passes\n"], tmp_path)
    assert len(passes) == 3 and len(set(passes)) == 3                  # passes of different lengths
    assert all(0.8 * T <= p <= 1.2 * T for p in passes)                # N(0, 1) clipped at 2 std of 10 %
    ts = np.arange(0.0, start + passes.sum() + 3 * pause + 1.0, 0.01)
    rng = np.random.default_rng(5)
    xs, vs = rng.uniform(-0.1, 0.1, (len(ts), 3)), rng.uniform(-0.2, 0.2, (len(ts), 3))
    out = probe(text, [f"human {fmt(t, x, v)}\n" for t, x, v in zip(ts, xs, vs)], tmp_path)
    h = 1e-6
    for t, x, v, got in zip(ts, xs, vs, out):
        k, s, moving = schedule(t, start, passes, pause)
        assert got[9] == k
        p = path(shape, R, span, s)
        assert got[:3] == pytest.approx(p, abs=1e-12)
        if not moving:
            assert got[3:9] == pytest.approx(np.zeros(6), abs=0)
        elif h < s * passes[k] and s < 1 - h / passes[k]:   # derivatives by central differences in time
            Tk = passes[k]
            pp, pm = path(shape, R, span, s + h / Tk), path(shape, R, span, s - h / Tk)
            vel, acc = (pp - pm) / (2 * h), (pp - 2 * p + pm) / h ** 2
            assert got[3:6] == pytest.approx(vel, abs=1e-7)
            assert got[6:9] == pytest.approx(acc, abs=2e-3)
        f_h = M_h * got[6:9] + B_h * got[3:6] - K_h * (x - got[:3]) - K_hv * (v - got[3:6])   # eq. 2
        assert got[10:13] == pytest.approx(f_h, rel=1e-12, abs=1e-12)
    seen = {int(g[9]) for g in out}
    assert seen == {-1, 0, 1, 2, 3}


def test_human_target_on_the_grinding_surface(tmp_path):
    text = ("[scene]\nkind = \"grinding\"\n[contact]\ncurvature_radius_m = 0.3\nroughness_m = 0.0005\n"
            "[human]\nsource = \"model\"\ntarget = \"arc\"\nsize_m = 0.08\npress_m = 0.002\nperiod_s = 6\n")
    ts = np.linspace(0.6, 6.4, 50)
    out = probe(text, [f"human {fmt(t, np.zeros(6))}\n" for t in ts] + [f"surface {fmt(0.05, 0.02)}\n"], tmp_path)
    c = dict(offset=0.0, R=0.3, rough=0.0005, lam=0.01)
    for got in out[:-1]:
        z, n = surface(c, True, got[0], got[1])
        assert got[2] == pytest.approx(z - 0.002, abs=1e-12)               # pressed 2 mm below the surface
        assert got[5] == pytest.approx(-(n[0] * got[3] + n[1] * got[4]) / n[2], rel=1e-9, abs=1e-12)  # stays on it
    z, n = surface(c, True, 0.05, 0.02)
    assert out[-1] == pytest.approx([z, *n], abs=1e-12)


# ---- joint friction ----

def test_joint_friction_models(tmp_path):
    rng = np.random.default_rng(2)
    dqs = rng.uniform(-2, 2, (50, 7))
    b = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    (viscous,) = [probe(f"[friction]\nmodel = \"viscous\"\nviscous_Nms_rad = [{fmt(b).replace(' ', ', ')}]\n",
                        [f"friction {fmt(dq)}\n" for dq in dqs], tmp_path)]
    for dq, tau in zip(dqs, viscous):
        assert tau == pytest.approx(-b * dq, rel=1e-14)
    phi1 = np.array([0.546, 0.872, 0.641, 1.279, 0.839, 0.303, 0.565])     # reference/panda.md
    phi2, phi3 = rng.uniform(3, 20, 7), rng.uniform(-0.05, 0.05, 7)
    text = (f"[friction]\nmodel = \"identified\"\nphi2_s_rad = [{fmt(phi2).replace(' ', ', ')}]\n"
            f"phi3_rad_s = [{fmt(phi3).replace(' ', ', ')}]\n")
    ident = probe(text, [f"friction {fmt(dq)}\n" for dq in dqs] + [f"friction {fmt(np.zeros(7))}\n"], tmp_path)
    for dq, tau in zip(dqs, ident):
        gaz = phi1 / (1 + np.exp(-phi2 * (dq + phi3))) - phi1 / (1 + np.exp(-phi2 * phi3))   # Gaz et al.
        assert tau == pytest.approx(-gaz, rel=1e-12, abs=1e-15)
        fast = np.abs(dq) > 0.1
        assert np.all(tau[fast] * dq[fast] < 0)                            # it opposes motion
    assert ident[-1] == pytest.approx(np.zeros(7), abs=1e-15)              # none at rest
    off = probe("[friction]\nmodel = \"off\"\n", [f"friction {fmt(dqs[0])}\n"], tmp_path)
    assert off[0] == pytest.approx(np.zeros(7), abs=0)
