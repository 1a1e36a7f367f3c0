"""varimp_math fk/jacobian against an independent numpy product of the Panda's Craig DH transforms (Franka
Emika's FCI documentation, written out below), at 1000 random configurations; bad input lines are named."""

import subprocess

import numpy as np
import pytest

from conftest import ROOT

MATH = ROOT / "build" / "bin" / "varimp_math"
# a(i-1), d(i), alpha(i-1), as in Franka's documentation
DH = [
    (0, 0.333, 0),
    (0, 0, -np.pi / 2),
    (0, 0.316, np.pi / 2),
    (0.0825, 0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0, 0, np.pi / 2),
    (0.088, 0, np.pi / 2),
]
Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])


def craig(a, d, alpha, theta):
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -d * sa], [st * sa, ct * sa, ca, d * ca], [0, 0, 0, 1]])


def fk_numpy(q, tcp=False):
    T = np.eye(4)
    for (a, d, alpha), qi in zip(DH, q):
        T = T @ craig(a, d, alpha, qi)
    T = T @ craig(0, 0.107, 0, 0)
    if tcp:
        T = T @ craig(0, 0.1034, 0, -np.pi / 4)
    return T


def run(args, lines):
    r = subprocess.run([str(MATH), *args], input="".join(lines), capture_output=True, text=True, timeout=60)
    return r


@pytest.mark.parametrize("tcp", [False, True])
def test_fk_matches_numpy_dh(tcp):
    rng = np.random.default_rng(3)
    qs = rng.uniform(Q_MIN, Q_MAX, size=(1000, 7))
    r = run(["fk", "--tcp"] if tcp else ["fk"], [" ".join(repr(float(x)) for x in q) + "\n" for q in qs])
    assert r.returncode == 0, r.stderr
    out = np.array([[float(v) for v in line.split()] for line in r.stdout.splitlines()])
    assert out.shape == (1000, 12)
    for q, row in zip(qs, out):
        T = fk_numpy(q, tcp)
        assert np.max(np.abs(row[:3] - T[:3, 3])) < 1e-9
        assert np.max(np.abs(row[3:].reshape(3, 3) - T[:3, :3])) < 1e-9


def test_jacobian_matches_central_differences_of_numpy_fk():
    rng = np.random.default_rng(4)
    qs = rng.uniform(Q_MIN, Q_MAX, size=(200, 7))
    r = run(["jacobian"], [" ".join(repr(float(x)) for x in q) + "\n" for q in qs])
    assert r.returncode == 0, r.stderr
    for q, line in zip(qs, r.stdout.splitlines()):
        J = np.array([float(v) for v in line.split()]).reshape(6, 7)
        h = 1e-6
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = h
            Tp, Tm = fk_numpy(q + dq), fk_numpy(q - dq)
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            W = (Tp[:3, :3] @ Tm[:3, :3].T - Tm[:3, :3] @ Tp[:3, :3].T) / (4 * h)  # skew(omega)
            w = np.array([W[2, 1], W[0, 2], W[1, 0]])
            assert np.max(np.abs(J[:3, j] - v)) < 1e-6
            assert np.max(np.abs(J[3:, j] - w)) < 1e-6


@pytest.mark.parametrize(
    "line, why",
    [
        ("0 0 0 0 0 0\n", "expected 7 numbers"),
        ("0 0 0 nan 0 0 0\n", "field 4: not a finite number"),
        ("0 0 0 0 0 0 0 0\n", "more than 7"),
        ("0 0 x 0 0 0 0\n", "field 3"),
    ],
)
def test_bad_lines_are_named(line, why):
    r = run(["fk"], ["0 0 0 0 0 0 0\n", line])
    assert r.returncode == 1
    assert "line 2" in r.stderr and why in r.stderr
    assert len(r.stdout.splitlines()) == 1
