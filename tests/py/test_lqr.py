"""The LQR gain table (varimp_math lqr) against scipy's solve_discrete_are on the full 6x6 problem of
eq. 28 discretised by zero-order hold, and against the continuous-time oracle as dt shrinks."""

import subprocess

import numpy as np
import pytest
import scipy.linalg

from conftest import ROOT

MATH = ROOT / "build" / "bin" / "varimp_math"


def random_spd(rng, n, lo=1e-3, hi=10.0):
    Qs = []
    for _ in range(n):
        V, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        lam = np.exp(rng.uniform(np.log(lo), np.log(hi), size=3))
        Qs.append(V @ np.diag(lam) @ V.T)
    return Qs


def lqr_table(Qs, r, dt):
    lines = "".join(
        " ".join(repr(float(Q[i, j])) for i, j in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]) + "\n" for Q in Qs
    )
    p = subprocess.run(
        [str(MATH), "lqr", "--r", repr(r), "--dt", repr(dt)], input=lines, capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, p.stderr
    out = np.array([[float(v) for v in line.split()] for line in p.stdout.splitlines()])
    return out[:, :9].reshape(-1, 3, 3), out[:, 9:].reshape(-1, 3, 3)


def scipy_gains(Q, r, dt):
    """[K, D] = (R + B'PB)^-1 B'PA for the 6-state double integrator, Q6 = diag(Q, 0), R = r I.
    Scaled by 1/r (gains are invariant), with the Riccati residual checked."""
    I, Z = np.eye(3), np.zeros((3, 3))
    A = np.block([[I, dt * I], [Z, I]])
    B = np.vstack([0.5 * dt * dt * I, dt * I])
    Q6 = np.block([[Q / r, Z], [Z, Z]])
    R = np.eye(3)
    P = scipy.linalg.solve_discrete_are(A, B, Q6, R)
    S = R + B.T @ P @ B
    residual = A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(S, B.T @ P @ A) + Q6 - P
    assert np.linalg.norm(residual) <= 1e-8 * np.linalg.norm(P)
    G = np.linalg.solve(S, B.T @ P @ A)
    return G[:, :3], G[:, 3:]


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def test_table_matches_scipy_dare_on_1000_random_Q():
    rng = np.random.default_rng(11)
    Qs = random_spd(rng, 1000)
    K, D = lqr_table(Qs, 1e-6, 1e-3)
    worst = 0.0
    for Q, k, d in zip(Qs, K, D):
        k_ref, d_ref = scipy_gains(Q, 1e-6, 1e-3)
        worst = max(worst, rel(k, k_ref), rel(d, d_ref))
        assert np.allclose(k, k.T, atol=1e-9 * np.abs(k).max()) and np.allclose(d, d.T, atol=1e-9 * np.abs(d).max())
    assert worst < 1e-3, worst
    print(f"worst relative Frobenius error against scipy: {worst:.2e}")


def test_approaches_the_continuous_oracle_as_dt_shrinks():
    rng = np.random.default_rng(12)
    Qs = random_spd(rng, 20, 0.1, 1.0)
    errors = []
    for dt in (1e-3, 1e-4, 1e-5):
        K, D = lqr_table(Qs, 1e-6, dt)
        e = 0.0
        for Q, k, d in zip(Qs, K, D):
            lam, V = np.linalg.eigh(Q)
            kc = np.sqrt(lam / 1e-6)  # k = sqrt(q/r), d = sqrt(2k)
            e = max(e, rel(k, V @ np.diag(kc) @ V.T), rel(d, V @ np.diag(np.sqrt(2 * kc)) @ V.T))
        errors.append(e)
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3
    # the discretisation error shrinks about linearly with dt
    assert errors[0] / errors[1] > 5 and errors[1] / errors[2] > 5


@pytest.mark.parametrize(
    "line, why",
    [("1 0 0 -1 0 1\n", "not SPD"), ("1 0 0 1 0\n", "expected 6 numbers"), ("1e-9 0 0 1 0 1\n", "outside the table")],
)
def test_bad_q_is_named(line, why):
    p = subprocess.run(
        [str(MATH), "lqr", "--r", "1e-6"], input="1 0 0 1 0 1\n" + line, capture_output=True, text=True, timeout=60
    )
    assert p.returncode == 1 and "line 2" in p.stderr and why in p.stderr
