"""Teaching: the arm stiffness model by hand and over postures, demonstrations in and out, training,
the exported model evaluated by the firmware against the Python GMR, bad input, the one command."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT
from varimp_tools import arm_stiffness, demonstrations, gmr, gmr_model, training

MATH = ROOT / "build" / "bin" / "varimp_math"


def test_stiffness_model_hand_computed_posture():
    # shoulder at 0, hand 0.4 m ahead along x, elbow 0.2 m ahead and 0.15 m below:
    # l = (0.4, 0, 0), r = (0.2, 0, -0.15), r x l = (0, -0.06, 0): n = -y, the median axis (n x l) = +z;
    # d1 = 0.4, d2 = 0.06 / 0.4 = 0.15; eigenvalues 1 (x), 0.245 / 0.4 = 0.6125 (z), 2.7118 * 0.15 (y)
    C, lam, V = arm_stiffness.cds([0, 0, 0], [0.2, 0, -0.15], [0.4, 0, 0])
    assert np.allclose(lam[0], [1.0, 0.6125, 2.7118 * 0.15], rtol=0, atol=1e-15)
    assert np.allclose(C[0], np.diag([1.0, 0.40677, 0.6125]), atol=1e-12)
    assert np.allclose(V[0], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)
    # the CMS scales the volume only
    assert np.allclose(arm_stiffness.endpoint_stiffness([0, 0, 0], [0.2, 0, -0.15], [0.4, 0, 0], 500.0)[0], 500 * C[0])


def test_stiffness_model_second_hand_posture_and_rotation():
    # arm in the y-z plane: shoulder (0, 0, 0.5), elbow (0, 0.25, 0.5 - 0.1), hand (0, 0.45, 0.5)
    S, E, H = np.array([0, 0, 0.5]), np.array([0, 0.25, 0.4]), np.array([0, 0.45, 0.5])
    C, lam, _ = arm_stiffness.cds(S, E, H)
    d1 = 0.45
    d2 = np.linalg.norm(np.cross(E - S, H - S)) / d1  # = 0.1 (elbow 0.1 m below the line)
    assert d2 == pytest.approx(0.1, abs=1e-12)
    assert np.allclose(np.linalg.eigvalsh(C[0]), sorted([1.0, 0.245 / d1, 2.7118 * 0.1]), atol=1e-12)
    assert np.allclose(C[0] @ [0, 1, 0], [0, 1, 0], atol=1e-12)  # major axis along the shoulder-hand line
    # rotating the whole arm rotates the CDS: C(R x) = R C R^T
    a = 0.7
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    C_rot = arm_stiffness.cds(R @ S, R @ E, R @ H)[0][0]
    assert np.allclose(C_rot, R @ C[0] @ R.T, atol=1e-12)


def random_postures(rng, n, upper=(0.28, 0.32), fore=(0.24, 0.28), reach=(0.5, 0.97)):
    """Realistic: segment lengths of adult arms (upper arm, forearm to the grip), the hand 0.26 m or more
    from the shoulder, any direction, any swivel."""
    S = np.zeros((n, 3))
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    L1, L2 = rng.uniform(*upper, n), rng.uniform(*fore, n)
    H = S + (rng.uniform(*reach, n) * (L1 + L2))[:, None] * u
    E = np.vstack(
        [demonstrations.elbow_positions(S[i : i + 1], H[i : i + 1], L1[i], L2[i], rng.uniform(-1, 1)) for i in range(n)]
    )
    return S, E, H


def test_eigenvalue_order_over_realistic_postures_and_spd():
    rng = np.random.default_rng(4)
    S, E, H = random_postures(rng, 20000)
    C, lam, V = arm_stiffness.cds(S, E, H)
    assert np.all(lam[:, 0] > lam[:, 1]) and np.all(lam[:, 1] > lam[:, 2]) and np.all(lam[:, 2] > 0)
    assert np.all(np.linalg.eigvalsh(C) > 0)
    assert np.allclose(np.einsum("nji,njk->nik", V, V), np.eye(3), atol=1e-12)  # orthonormal axes
    # the documented criterion: median > minor exactly when d1 d2 < alpha1 / alpha2 (any arm)
    S2, E2, H2 = random_postures(rng, 20000, upper=(0.26, 0.40), fore=(0.22, 0.36))
    _, lam2, _ = arm_stiffness.cds(S2, E2, H2)
    area2 = np.linalg.norm(np.cross(E2 - S2, H2 - S2), axis=1)
    assert np.array_equal(lam2[:, 1] > lam2[:, 2], area2 < 0.2450 / 2.7118)


def test_every_demonstrated_cds_is_spd():
    demos = demonstrations.synthesise()
    assert len(demos) == 5 and all(abs(np.diff(d.time_s).mean() - 0.01) < 1e-9 for d in demos)
    person = demonstrations.Person()
    for d in demos:
        # a 1.75 m adult: upper arm 0.186 H = 0.3255 m, elbow to grip (0.146 + 0.4 x 0.108) H = 0.3311 m
        assert np.allclose(np.linalg.norm(d.elbow - d.shoulder, axis=1), 0.186 * 1.75)
        assert np.allclose(np.linalg.norm(d.hand - d.elbow, axis=1), 0.18920 * 1.75)
        C, lam, _ = arm_stiffness.cds(d.shoulder, d.elbow, d.hand)
        assert np.all(np.linalg.eigvalsh(C) > 0)
        assert np.all(lam[:, 0] > lam[:, 1])
        # eq. 4's median > minor exactly where d1 d2 < alpha1 / alpha2 (0.0903 m^2); an adult's arm
        # (0.3255 x 0.3311 = 0.108 m^2 at most) passes it only when stretched far enough
        area = np.linalg.norm(np.cross(d.elbow - d.shoulder, d.hand - d.shoulder), axis=1)
        assert np.array_equal(lam[:, 1] > lam[:, 2], area < 0.2450 / 2.7118)
        np.linalg.cholesky(C)
    # standing where a person pulls this door: in front of its plane, beside its handle, shoulder at 0.818 H
    task = demonstrations.DoorTask()
    sh = person.shoulder_m(task)
    handle0 = demonstrations.handle_path(task, np.zeros(1), 1.0)[0]
    assert sh[0] == pytest.approx(handle0[0] - 0.40) and sh[1] == pytest.approx(handle0[1] - 0.15)
    assert sh[2] - (task.handle_z_m - 1.05) == pytest.approx(0.818 * 1.75)
    reach = np.linalg.norm(demos[0].hand - demos[0].shoulder, axis=1) / (person.upper_arm_m + person.forearm_m)
    assert 0.6 < reach.min() and reach.max() < 0.95  # within a comfortable reach, never a straight arm
    # seeded: the same seed gives the same data, another seed other trials
    again = demonstrations.synthesise()
    assert np.array_equal(demos[3].elbow, again[3].elbow)
    assert not np.array_equal(demos[0].shoulder, demonstrations.synthesise(seed=2)[0].shoulder)


def test_csv_round_trip_with_extra_columns(tmp_path):
    d = demonstrations.synthesise(1)[0]
    path = tmp_path / "demo.csv"
    demonstrations.write_csv(path, d)
    back = demonstrations.read_csv(path)
    assert np.allclose(back.hand, d.hand, atol=0) and np.allclose(back.time_s, d.time_s, atol=1e-4)
    # extra columns and another column order are fine
    rows = list(csv.reader(open(path)))
    shuffled = tmp_path / "mocap.csv"
    with open(shuffled, "w", newline="") as f:
        w = csv.writer(f)
        order = list(reversed(range(len(rows[0]))))
        for r in rows:
            w.writerow([r[i] for i in order] + (["marker_quality"] if r is rows[0] else ["0.9"]))
    assert np.array_equal(demonstrations.read_csv(shuffled).elbow, back.elbow)


def write_rows(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


GOOD = ["0.0", "0.1", "0", "0.65", "0.2", "0.1", "0.4", "0.45", "0.05", "0.45"]


@pytest.mark.parametrize(
    "header, rows, where, what",
    [
        (
            demonstrations.COLUMNS[:4] + demonstrations.COLUMNS[5:],
            [GOOD[:4] + GOOD[5:]],
            ":1:",
            "missing column 'elbow_x_m'",
        ),
        (demonstrations.COLUMNS, [GOOD, ["0.01"] + GOOD[1:8] + ["nan", "0.45"]], ":3:9:", "not a finite number"),
        (demonstrations.COLUMNS, [GOOD, ["0.01", "0.1", "abc"] + GOOD[3:]], ":3:3:", "'abc' in column 'shoulder_y_m'"),
        (demonstrations.COLUMNS, [GOOD, ["0.0"] + GOOD[1:]], ":3:1:", "does not increase"),
        (demonstrations.COLUMNS, [GOOD[:5]], ":2:6:", "row ends before column 'elbow_y_m'"),
    ],
)
def test_bad_csv_is_named(tmp_path, header, rows, where, what):
    path = tmp_path / "bad.csv"
    write_rows(path, header, rows)
    with pytest.raises(demonstrations.DemoError) as e:
        demonstrations.read_csv(path)
    assert str(path) + where in str(e.value) and what in str(e.value), str(e.value)


def run_teach(*args, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "varimp_tools.teach", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={"PYTHONPATH": str(ROOT / "tools"), "PATH": "/usr/bin:/bin"},
    )


def test_bad_input_to_the_command_writes_nothing(tmp_path):
    demos = tmp_path / "demos"
    demos.mkdir()
    d = demonstrations.synthesise(1)[0]
    demonstrations.write_csv(demos / "a.csv", d)
    (demos / "b.csv").write_text(",".join(demonstrations.COLUMNS) + "\n" + ",".join(GOOD[:9] + ["x"]) + "\n")
    out = tmp_path / "out"
    r = run_teach("--demos", str(demos), "--out", str(out))
    assert r.returncode == 1 and "b.csv:2:10:" in r.stderr and "'x' in column 'hand_z_m'" in r.stderr, r.stderr
    assert not out.exists()
    # too few samples for K components
    (demos / "b.csv").unlink()
    short = demonstrations.Demo("short", d.time_s[:30], d.shoulder[:30], d.elbow[:30], d.hand[:30])
    (demos / "a.csv").unlink()
    demonstrations.write_csv(demos / "short.csv", short)
    r = run_teach("--demos", str(demos), "--out", str(out), "--components", "5")
    assert r.returncode == 1 and str(demos) in r.stderr and "30 samples" in r.stderr and "at least 50" in r.stderr, (
        r.stderr
    )
    assert not out.exists()


def test_one_command_and_the_firmware_matches_the_python_gmr(tmp_path):
    out = tmp_path / "teach"
    r = run_teach("--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "teach.json").read_text())
    assert summary["seconds"] < 60 and summary["components"] >= 2 and len(summary["sweep"]) == 10
    for name in ("model.gmr", "k_sweep.csv", "k_sweep.png", "fig3_demonstrations.png", "fig3_reproduction.png"):
        assert (out / name).stat().st_size > 0, name
    assert len(list((out / "demos").glob("*.csv"))) == 5
    # the exported model, by the firmware, against the Python GMR: 1000 points along and off the data
    model = read_model(out / "model.gmr")
    demos = [demonstrations.read_csv(p) for p in sorted((out / "demos").glob("*.csv"))]
    rng = np.random.default_rng(0)
    along = np.vstack([d.hand for d in demos])[rng.choice(sum(len(d.hand) for d in demos), 500)]
    off = along + rng.normal(0, 0.1, size=along.shape)
    X = np.vstack([along, off])
    lines = "".join(" ".join(repr(float(v)) for v in x) + "\n" for x in X)
    p = subprocess.run(
        [str(MATH), "gmr", "--model", str(out / "model.gmr")], input=lines, capture_output=True, text=True, timeout=60
    )
    assert p.returncode == 0, p.stderr
    fw = np.array([[float(v) for v in line.split()] for line in p.stdout.splitlines()]).reshape(-1, 3, 3)
    py = gmr.cds(model, X)
    rel = np.abs(fw - py).max(axis=(1, 2)) / np.abs(py).max(axis=(1, 2))
    assert rel.max() < 1e-9, rel.max()
    print(f"firmware GMR against the Python GMR at {len(X)} points: worst relative difference {rel.max():.2e}")


def read_model(path):
    """Reads the model file back (test-side parser of the documented format)."""
    lines = path.read_text().splitlines()
    kv = {}
    comps = []
    for line in lines:
        key, *vals = line.split()
        if key == "component":
            comps.append({})
        elif comps and key in ("weight", "mean", "covariance"):
            comps[-1][key] = np.array([float(v) for v in vals])
        else:
            kv[key] = vals
    D = int(kv["input_dim"][0])
    return gmr_model.GmrModel(
        np.array([c["weight"][0] for c in comps]),
        np.array([c["mean"] for c in comps]),
        np.array([c["covariance"].reshape(D + 6, D + 6) for c in comps]),
        kv["input"],
        float(kv["l_diag_min"][0]),
        float(kv["cond_max"][0]),
        float(kv["eig_max"][0]),
    )


def test_k_choice_follows_the_curve():
    curve = [(1, 10.0, 0, 0), (2, 14.0, 0, 0), (3, 16.0, 0, 0), (4, 16.3, 0, 0), (5, 16.4, 0, 0)]
    assert training.choose_k(curve, knee=0.1) == 3  # 3 -> 4 adds 0.3 < 0.4 = 10 % of the 1 -> 2 gain
    assert training.choose_k(curve, knee=0.05) == 4  # 3 -> 4 adds 0.3 >= 0.2, 4 -> 5 adds 0.1 < 0.2
    assert training.choose_k(curve, knee=0.6) == 2  # 2 -> 3 adds 2.0 < 2.4


def test_unreachable_door_is_refused_by_name(tmp_path):
    r = run_teach("--out", str(tmp_path / "o"), "--front", "0.9", "--quiet")
    assert r.returncode == 1 and "--front" in r.stderr and not (tmp_path / "o").exists(), r.stderr
