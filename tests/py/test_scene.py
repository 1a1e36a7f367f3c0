"""The plant's scenes: the TOML scene files (every shipped file loads and round-trips; bad files are
refused naming the key), and each scene law against an independent numpy implementation written from
the papers: paper 2's virtual fields (Section V, levels of V-C), the carving and grinding contact, the
human operator of eq. 2 with its paths and pass timing, and the joint friction models."""

import subprocess

import numpy as np
import pytest
from scene_reference import contact, paper2_field, path, schedule, surface

from conftest import ROOT, assert_refused

URDF = ROOT / "sim_plant" / "models" / "panda.urdf"
PROBE = ROOT / "build" / "tests" / "plant_probe"
PLANT = ROOT / "build" / "bin" / "varimp_plant"
SCENES = sorted((ROOT / "sim_plant" / "scenes").glob("*.toml"))


def probe(scene_text, lines, tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(scene_text)
    p = subprocess.run(
        [str(PROBE), str(URDF)], input=f"scene {path}\n" + "".join(lines), capture_output=True, text=True, timeout=120
    )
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
    for key in (
        "kind =",
        "duration_s = 10",
        "q0_rad =",
        "radius_m = 0.3",
        "torque_Nm =",
        "level = 0",
        "stiffness_N_m = 20000",
        "K_h_N_m = 300",
        'target = "circle"',
        "phi2_s_rad =",
    ):
        assert key in out
    assert "range [0.05, 2] m" in out and "one of circle|eight|arc" in out


BAD = [
    ('[scene]\nkind = "door"\n[door]\nradus_m = 0.3\n', ":4: unknown key door.radus_m"),
    ('[scene]\nkind = "door"\n[doors]\nradius_m = 0.3\n', ":3: unknown table [doors]"),
    ('[scene]\nkind = "door"\n[door]\nradius_m = "wide"\n', ":4: door.radius_m: must be a number"),
    ('[scene]\nkind = "door"\n[door]\nradius_m = 3.0\n', "door.radius_m: 3 is outside [0.05, 2] m"),
    ('[scene]\nkind = "door"\n[door]\nhinge_offset_m = [0.1]\n', "door.hinge_offset_m: must be an array of 2 numbers"),
    ('[scene]\nkind = "door"\n[door]\nhinge_offset_m = [0.1, "x"]\n', "door.hinge_offset_m[1]: must be a number"),
    (
        '[scene]\nkind = "door"\n[door]\nhinge_offset_m = [0.1, 0.9]\n',
        "door.hinge_offset_m: [1] = 0.9 is outside [-0.5, 0.5] m",
    ),
    ('[scene]\nkind = "room"\n', "scene.kind: must be one of free|door|field|carving|grinding"),
    ('[scene]\nkind = "door"\nduration_s = nan\n', "scene.duration_s: nan is outside"),
    ('[scene]\nkind = "field"\n[field]\nlevel = 6\n', "field.level: 6 is outside [0, 5]"),
    ('[scene]\nkind = "field"\n[field]\nlevel = 2.5\n', "field.level: must be an integer"),
    ('[scene]\nkind = "field"\n[door]\nradius_m = 0.3\n', 'table [door] does not apply to scene.kind = "field"'),
    ('[scene]\nkind = "door\n', ":2:"),  # malformed TOML: line and column
    ('kind = "door"\n', "'kind' must be inside a table"),
    ("[arm]\ngravity_compensation = 1\n", "arm.gravity_compensation: must be true or false"),
    ("[arm]\nq0_rad = [0, 0, 0, 0, 0, 0]\n", "arm.q0_rad: must be an array of 7 numbers"),
    ('[friction]\nmodel = "identified"\n', "friction.phi2_s_rad and friction.phi3_rad_s are required"),
    ("[friction]\nviscous_Nms_rad = [1, 1, 1, 1, 1, 1, 20]\n", "friction.viscous_Nms_rad: [6] = 20 is outside [0, 10]"),
    ('[scene]\nkind = "door"\n[door.intervention]\nstart_s = 5\nend_s = 4\n', "door.intervention.end_s is before"),
    (
        '[scene]\nkind = "grinding"\n[contact]\ncurvature_radius_m = 0.1\n[human]\nsource = "model"\nsize_m = 0.2\n',
        "human.size_m must be smaller than contact.curvature_radius_m",
    ),
    (
        '[scene]\nkind = "carving"\n[contact]\ntool_frequency_Hz = 400\n',
        "contact.tool_frequency_Hz: 400 is outside [0, 250] Hz",
    ),
    ('[human]\nsource = "model"\ntarget = "square"\n', "human.target: must be one of circle|eight|arc"),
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
    text = f'[scene]\nkind = "field"\n[field]\nkind = "{kind}"\nlevel = {level}\n'
    if kind == "periodic" and level == 0:  # Section V-B's coefficients, written out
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
    text = (
        f'[scene]\nkind = "{kind}"\n[contact]\nstiffness_N_m = {c["k"]}\ndamping_Ns_m = {c["c"]}\n'
        f"drag_Ns_m = {c['drag']}\nmu = {c['mu']}\nv_eps_m_s = {c['eps']}\noffset_m = {c['offset']}\n"
        f"curvature_radius_m = {c['R']}\nroughness_m = {c['rough']}\nroughness_wavelength_m = {c['lam']}\n"
        f"tool_amplitude_N = {c['A']}\ntool_frequency_Hz = {c['f']}\n"
    )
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
    assert 50 < touching < 290  # both sides of the surface were probed


def test_contact_by_hand(tmp_path):
    # a flat board 1 mm above the tool, tool at rest, no vibration: F = k * 1 mm straight up
    text = '[scene]\nkind = "carving"\n[contact]\nstiffness_N_m = 20000\noffset_m = 0.001\ntool_amplitude_N = 0\n'
    (at_rest, above, sliding) = probe(
        text, ["contact 0 0 0 0 0 0 0\n", "contact 0 0 0.002 0 0 0 0\n", "contact 0 0 0 0.1 0 0 0\n"], tmp_path
    )
    assert at_rest == pytest.approx([0, 0, 20.0, 0.001], abs=1e-12)
    assert above == pytest.approx([0, 0, 0, -0.001], abs=1e-12)
    # sliding along +x at 0.1 m/s: drag 20 Ns/m * 0.1 + Coulomb 0.3 * 20 N (smoothing: 0.1 / sqrt(0.1^2 + 1e-6))
    assert sliding[0] == pytest.approx(-(2.0 + 6.0 * 0.1 / np.sqrt(0.01 + 1e-6)), rel=1e-12)
    assert sliding[2] == pytest.approx(20.0, rel=1e-12)


# ---- the human operator (paper 2, eq. 2) ----


@pytest.mark.parametrize("shape", ["circle", "eight", "arc"])
def test_human_operator_follows_its_path_with_eq2(shape, tmp_path):
    K_h, K_hv, M_h, B_h, R, span, T, start, pause = 250.0, 25.0, 2.5, 6.0, 0.07, 1.7, 4.0, 0.5, 0.8
    text = (
        f'[human]\nsource = "model"\ntarget = "{shape}"\nK_h_N_m = {K_h}\nK_hv_Ns_m = {K_hv}\nM_h_kg = {M_h}\n'
        f"B_h_Ns_m = {B_h}\nsize_m = {R}\narc_span_rad = {span}\nperiod_s = {T}\niterations = 3\n"
        f"timing_variation = 0.1\npause_s = {pause}\nstart_s = {start}\nseed = 11\n"
    )
    (passes,) = probe(text, ["passes\n"], tmp_path)
    assert len(passes) == 3 and len(set(passes)) == 3  # passes of different lengths
    assert all(0.8 * T <= p <= 1.2 * T for p in passes)  # N(0, 1) clipped at 2 std of 10 %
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
        elif h < s * passes[k] and s < 1 - h / passes[k]:  # derivatives by central differences in time
            Tk = passes[k]
            pp, pm = path(shape, R, span, s + h / Tk), path(shape, R, span, s - h / Tk)
            vel, acc = (pp - pm) / (2 * h), (pp - 2 * p + pm) / h**2
            assert got[3:6] == pytest.approx(vel, abs=1e-7)
            assert got[6:9] == pytest.approx(acc, abs=2e-3)
        f_h = M_h * got[6:9] + B_h * got[3:6] - K_h * (x - got[:3]) - K_hv * (v - got[3:6])  # eq. 2
        assert got[10:13] == pytest.approx(f_h, rel=1e-12, abs=1e-12)
    seen = {int(g[9]) for g in out}
    assert seen == {-1, 0, 1, 2, 3}


def test_human_target_on_the_grinding_surface(tmp_path):
    text = (
        '[scene]\nkind = "grinding"\n[contact]\ncurvature_radius_m = 0.3\nroughness_m = 0.0005\n'
        '[human]\nsource = "model"\ntarget = "arc"\nsize_m = 0.08\npress_m = 0.002\nperiod_s = 6\n'
    )
    ts = np.linspace(0.6, 6.4, 50)
    out = probe(text, [f"human {fmt(t, np.zeros(6))}\n" for t in ts] + [f"surface {fmt(0.05, 0.02)}\n"], tmp_path)
    c = dict(offset=0.0, R=0.3, rough=0.0005, lam=0.01)
    for got in out[:-1]:
        z, n = surface(c, True, got[0], got[1])
        assert got[2] == pytest.approx(z - 0.002, abs=1e-12)  # pressed 2 mm below the surface
        assert got[5] == pytest.approx(-(n[0] * got[3] + n[1] * got[4]) / n[2], rel=1e-9, abs=1e-12)  # stays on it
    z, n = surface(c, True, 0.05, 0.02)
    assert out[-1] == pytest.approx([z, *n], abs=1e-12)


# ---- joint friction ----


def test_joint_friction_models(tmp_path):
    rng = np.random.default_rng(2)
    dqs = rng.uniform(-2, 2, (50, 7))
    b = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    (viscous,) = [
        probe(
            f'[friction]\nmodel = "viscous"\nviscous_Nms_rad = [{fmt(b).replace(" ", ", ")}]\n',
            [f"friction {fmt(dq)}\n" for dq in dqs],
            tmp_path,
        )
    ]
    for dq, tau in zip(dqs, viscous):
        assert tau == pytest.approx(-b * dq, rel=1e-14)
    phi1 = np.array([0.546, 0.872, 0.641, 1.279, 0.839, 0.303, 0.565])  # reference/panda.md
    phi2, phi3 = rng.uniform(3, 20, 7), rng.uniform(-0.05, 0.05, 7)
    text = (
        f'[friction]\nmodel = "identified"\nphi2_s_rad = [{fmt(phi2).replace(" ", ", ")}]\n'
        f"phi3_rad_s = [{fmt(phi3).replace(' ', ', ')}]\n"
    )
    ident = probe(text, [f"friction {fmt(dq)}\n" for dq in dqs] + [f"friction {fmt(np.zeros(7))}\n"], tmp_path)
    for dq, tau in zip(dqs, ident):
        gaz = phi1 / (1 + np.exp(-phi2 * (dq + phi3))) - phi1 / (1 + np.exp(-phi2 * phi3))  # Gaz et al.
        assert tau == pytest.approx(-gaz, rel=1e-12, abs=1e-15)
        fast = np.abs(dq) > 0.1
        assert np.all(tau[fast] * dq[fast] < 0)  # it opposes motion
    assert ident[-1] == pytest.approx(np.zeros(7), abs=1e-15)  # none at rest
    off = probe('[friction]\nmodel = "off"\n', [f"friction {fmt(dqs[0])}\n"], tmp_path)
    assert off[0] == pytest.approx(np.zeros(7), abs=0)


# ---- the practised operator (sim_plant/scene/human_practice.hpp) ----

FIELD_HUMAN = (
    '[scene]\nkind = "field"\n[field]\nkind = "{kind}"\nlevel = {level}\nk_N_m = [{k}, {k}]\n'
    '[human]\nsource = "model"\n'
    'target = "circle"\nsize_m = {R}\nperiod_s = 9.0\nK_h_N_m = 300\nK_hv_Ns_m = 30\n{extra}'
)


def divergence_along_path(kind, level, R, T):
    """The field's largest dd_j/dx_j and dd_j/dx'_j along the circle (numpy, from paper 2's field)."""
    s = np.linspace(0, 1, 4001)
    h, div, div_v = 1e-6, np.zeros(2), np.zeros(2)
    for si in s:
        x = path("circle", R, 0, si)
        v = np.array([-R * 2 * np.pi * np.sin(2 * np.pi * si), R * 2 * np.pi * np.cos(2 * np.pi * si), 0]) / T
        for j in range(2):
            e = np.eye(3)[j] * h
            div[j] = max(
                div[j], (paper2_field(kind, level, x + e, v)[j] - paper2_field(kind, level, x - e, v)[j]) / (2 * h)
            )
            div_v[j] = max(
                div_v[j], (paper2_field(kind, level, x, v + e)[j] - paper2_field(kind, level, x, v - e)[j]) / (2 * h)
            )
    return div, div_v


@pytest.mark.parametrize(
    "kind,level,R", [("linear", 5, 0.10), ("periodic", 5, 0.05), ("linear", 0, 0.10), ("periodic", 0, 0.05)]
)
def test_practised_operator_co_contracts_by_the_fields_divergence(kind, level, R, tmp_path):
    """K_h and K_hv per axis: the arm's own plus the field's largest divergence along the path (cocontraction 1);
    unpractised, or with cocontraction 0, the arm's own; z never changes (d_z = 0)."""
    div, div_v = divergence_along_path(kind, level, R, 9.0)
    (got,) = probe(
        FIELD_HUMAN.format(kind=kind, level=level, R=R, k=28 if kind == "periodic" else 20, extra=""),
        ["impedance\n"],
        tmp_path,
    )
    assert got[:2] == pytest.approx(300 + div, rel=1e-6) and got[3:5] == pytest.approx(30 + div_v, rel=1e-6)
    assert got[2] == 300 and got[5] == 30
    if kind == "linear" and level == 5:  # hand values: k = 8 (1 + 5 L) = 208 N/m, b = 0.4 (1 + 2 L) = 4.4 Ns/m
        assert got == pytest.approx([508, 508, 300, 34.4, 34.4, 30], rel=1e-6)
    for extra in ("practised = false\n", "cocontraction = 0.0\n"):
        (got,) = probe(
            FIELD_HUMAN.format(kind=kind, level=level, R=R, k=28 if kind == "periodic" else 20, extra=extra),
            ["impedance\n"],
            tmp_path,
        )
        assert got == pytest.approx([300, 300, 300, 30, 30, 30], abs=0)


def profile_csv(path, g, F):
    path.write_text(
        "progress,F_x_N,F_y_N\n" + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n" for a, (b, c) in zip(g, F))
    )


def test_practised_operator_adds_its_feedforward_over_the_progress(tmp_path):
    """f_h = eq. 2 + F_ff(g) in x and y, F_ff linear between the profile's nodes, g = pass + phase (0 before the
    first pass, pass + 1 in the pause after it, the passes' count after the last); unpractised: eq. 2 alone."""
    g = np.array([0.0, 0.3, 1.0, 1.6, 2.0])
    F = np.array([[1.0, -2.0], [4.0, 0.5], [-3.0, 2.0], [0.0, 0.0], [2.5, -1.0]])
    profile_csv(tmp_path / "ff.csv", g, F)
    scene = (
        '[human]\nsource = "model"\ntarget = "circle"\nsize_m = 0.05\nperiod_s = 4.0\niterations = 2\n'
        "pause_s = 1.0\nstart_s = 0.5\nK_h_N_m = 200\nK_hv_Ns_m = 20\nM_h_kg = 2\nB_h_Ns_m = 5\n"
    )
    ts = np.arange(0.0, 12.0, 0.05)
    rng = np.random.default_rng(3)
    xs, vs = rng.uniform(-0.06, 0.06, (len(ts), 3)), rng.uniform(-0.1, 0.1, (len(ts), 3))
    lines = [f"human {fmt(t, x, v)}\n" for t, x, v in zip(ts, xs, vs)]
    with_ff = probe(scene + 'feedforward_file = "ff.csv"\n', lines, tmp_path)
    without = probe(scene + 'feedforward_file = "ff.csv"\npractised = false\n', lines, tmp_path)
    passes = [4.0, 4.0]
    for t, a, b in zip(ts, with_ff, without):
        k, s, moving = schedule(t, 0.5, passes, 1.0)
        progress = 0.0 if k < 0 else min(k + s, 2.0)
        assert a[13] == pytest.approx(progress, abs=1e-12) and b[13] == a[13]
        ff = np.array([np.interp(progress, g, F[:, 0]), np.interp(progress, g, F[:, 1]), 0.0])
        assert a[10:13] - b[10:13] == pytest.approx(ff, abs=1e-12)


def test_practice_learns_retention_times_old_plus_rate_times_the_generalised_feedback(tmp_path):
    """A practice trial: each node becomes retention F_ff + rate (Gaussian kernel mean of the arm's feedback force
    over the progress, width spread), against a numpy computation of the same from the probe's feedback forces."""
    nodes, spread, retention, rate = 20, 0.07, 0.8, 0.6
    g0 = np.linspace(0.0, 1.0, nodes + 1)
    F0 = np.c_[np.sin(3 * g0), np.cos(2 * g0)]
    profile_csv(tmp_path / "ff.csv", g0, F0)
    scene = (
        '[human]\nsource = "model"\ntarget = "circle"\nsize_m = 0.05\nperiod_s = 3.0\nstart_s = 0.5\n'
        f'K_h_N_m = 250\nK_hv_Ns_m = 25\nfeedforward_file = "ff.csv"\npractice_spread = {spread}\n'
        f"practice_retention = {retention}\npractice_rate = {rate}\n"
    )
    ts = np.arange(0.0, 5.0, 0.001)
    rng = np.random.default_rng(8)
    xs, vs = rng.uniform(-0.06, 0.06, (len(ts), 3)), rng.uniform(-0.1, 0.1, (len(ts), 3))
    out = probe(scene, [f"practise {fmt(t, x, v)}\n" for t, x, v in zip(ts, xs, vs)] + ["learned\n"], tmp_path)
    fb, learned = np.array(out[:-1]), out[-1].reshape(-1, 3)
    targets = probe(scene, [f"human {fmt(t, x, v)}\n" for t, x, v in zip(ts[::50], xs[::50], vs[::50])], tmp_path)
    for got, x, v, t in zip(fb[::50], xs[::50], vs[::50], ts[::50]):  # the feedback force is eq. 2's spring-damper
        h = targets.pop(0)
        assert got == pytest.approx(-250 * (x - h[:3]) - 25 * (v - h[3:6]), rel=1e-9, abs=1e-12)
    prog = np.array([0.0 if k < 0 else min(k + s, 1.0) for k, s, _ in (schedule(t, 0.5, [3.0], 1.0) for t in ts)])
    # hat weights at the bracketing nodes, then the Gaussian kernel across nodes
    j = np.clip(np.searchsorted(g0, prog, side="right") - 1, 0, nodes - 1)
    w = np.clip((prog - g0[j]) / (g0[j + 1] - g0[j]), 0, 1)
    S, W = np.zeros((nodes + 1, 2)), np.zeros(nodes + 1)
    np.add.at(S, j, (1 - w)[:, None] * fb[:, :2])
    np.add.at(W, j, 1 - w)
    np.add.at(S, j + 1, w[:, None] * fb[:, :2])
    np.add.at(W, j + 1, w)
    Kg = np.exp(-0.5 * ((g0[:, None] - g0[None, :]) / spread) ** 2)
    expect = retention * F0 + rate * (Kg @ S) / (Kg @ W)[:, None]
    assert learned[:, 0] == pytest.approx(g0, abs=1e-15)
    assert learned[:, 1:] == pytest.approx(expect, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize(
    "text,why",
    [
        ("progress,Fx,Fy\n0,0,0\n1,0,0\n", ':1: the header must be "progress,F_x_N,F_y_N"'),
        ("progress,F_x_N,F_y_N\n0,0,0\n0.5,nan,0\n1,0,0\n", ':3: field 2 is not a finite number: "nan"'),
        ("progress,F_x_N,F_y_N\n0,0,0\n0.5,1\n1,0,0\n", ":3: 3 fields expected"),
        ("progress,F_x_N,F_y_N\n0,0,0\n0.5,1,1,1\n1,0,0\n", ":3: more than 3 fields"),
        ("progress,F_x_N,F_y_N\n0,0,0\n0.5,0,0\n0.5,0,0\n1,0,0\n", ":4: progress must increase from row to row"),
        ("progress,F_x_N,F_y_N\n0,0,0\n0.5,150,0\n1,0,0\n", ":3: |F| above human.max_force_N"),
        ("progress,F_x_N,F_y_N\n0,0,0\n0.5,0,0\n", "the profile must run from progress 0 to 1"),
        ("progress,F_x_N,F_y_N\n0.1,0,0\n1,0,0\n", "the profile must run from progress 0 to 1"),
    ],
)
def test_a_bad_feedforward_profile_is_refused_naming_the_file_and_line(text, why, tmp_path):
    (tmp_path / "ff.csv").write_text(text)
    scene = tmp_path / "scene.toml"
    scene.write_text('[human]\nsource = "model"\nfeedforward_file = "ff.csv"\n')
    p = check(scene)
    assert p.returncode == 1 and not p.stdout
    assert f"{scene}: human.feedforward_file: {tmp_path / 'ff.csv'}" in p.stderr and why in p.stderr, p.stderr


@pytest.mark.parametrize("name", ["field_linear.toml", "carving.toml", "field_periodic.toml", "grinding.toml"])
def test_two_trials_of_one_subject_differ(name, tmp_path):
    """Every paper-2 scene varies a pass's duration from trial to trial (human.timing_variation, seeded by the trial):
    two trials of one subject are two different runs, the non-repetitive tasks' single pass too."""
    text = "\n".join(
        line
        for line in (ROOT / "sim_plant" / "scenes" / name).read_text().splitlines()
        if not line.startswith("seed =")
    )
    durations = []
    for seed in (1, 2):
        (passes,) = probe(text.replace("[human]\n", f"[human]\nseed = {seed}\n", 1), ["passes\n"], tmp_path)
        durations.append(passes)
    assert len(durations[0]) >= 1 and not np.array_equal(durations[0], durations[1])
    assert np.all(np.abs(durations[0] / np.mean(durations[0]) - 1) < 0.3)
