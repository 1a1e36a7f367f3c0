"""varimp_math mass/lambda (the firmware's Panda inertia, firmware/robot/panda_dynamics.cpp) against
pinocchio on sim_plant/models/panda.urdf (test-only reference) at 300 random configurations; a singular
configuration is refused by line."""

import subprocess

import numpy as np
import pinocchio as pin
import pytest

from conftest import ROOT

MATH = ROOT / "build" / "bin" / "varimp_math"
URDF = ROOT / "sim_plant" / "models" / "panda.urdf"
Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
MODEL = pin.buildModelFromUrdf(str(URDF))
DATA = MODEL.createData()


def run(args, qs):
    p = subprocess.run(
        [str(MATH), *args],
        input="".join(" ".join(repr(float(v)) for v in q) + "\n" for q in qs),
        capture_output=True,
        text=True,
        timeout=60,
    )
    return p


def random_configurations(n, seed):
    return np.random.default_rng(seed).uniform(Q_MIN, Q_MAX, size=(n, 7))


def test_mass_matrix_matches_pinocchio_crba():
    qs = random_configurations(300, 11)
    r = run(["mass"], qs)
    assert r.returncode == 0, r.stderr
    rows = r.stdout.splitlines()
    assert len(rows) == len(qs)
    worst = 0.0
    for q, row in zip(qs, rows):
        M = np.array([float(v) for v in row.split()]).reshape(7, 7)
        M_ref = pin.crba(MODEL, DATA, q)
        M_ref = np.triu(M_ref) + np.triu(M_ref, 1).T
        worst = max(worst, np.abs(M - M_ref).max() / np.abs(M_ref).max())
        assert np.allclose(M, M.T, rtol=0, atol=1e-14)
    print("mass matrix worst relative", worst)
    assert worst < 1e-12, worst


def test_cartesian_inertia_matches_pinocchio_at_the_tcp():
    qs = random_configurations(300, 12)
    fid = MODEL.getFrameId("panda_tcp")
    r = run(["lambda", "--tcp"], qs)
    assert r.returncode == 0, r.stderr
    worst = 0.0
    for q, row in zip(qs, r.stdout.splitlines()):
        L = np.array([float(v) for v in row.split()]).reshape(6, 6)
        pin.computeJointJacobians(MODEL, DATA, q)
        pin.updateFramePlacements(MODEL, DATA)
        J = pin.getFrameJacobian(MODEL, DATA, fid, pin.LOCAL_WORLD_ALIGNED)
        M = pin.crba(MODEL, DATA, q)
        M = np.triu(M) + np.triu(M, 1).T
        L_ref = np.linalg.inv(J @ np.linalg.solve(M, J.T))
        worst = max(worst, np.abs(L - L_ref).max() / np.abs(L_ref).max())
    print("Lambda worst relative", worst)
    assert worst < 1e-8, worst


def test_singular_configuration_is_refused_by_line():
    # q4 = q6 = 0 with the arm stretched: J loses rank, Lambda has no finite value
    r = run(["lambda", "--tcp"], [np.array([0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]), np.zeros(7)])
    assert r.returncode == 1
    assert "line 2" in r.stderr and "singular" in r.stderr
    assert len(r.stdout.splitlines()) == 1


def christoffel_coriolis(q, dq, h=1e-6):
    """C(q, dq) in the Christoffel form from pinocchio's M(q) (crba) by central differences, in numpy:
    C_ik = sum_j 1/2 (dM_ik/dq_j + dM_ij/dq_k - dM_jk/dq_i) dq_j."""

    def mass(x):
        M = pin.crba(MODEL, DATA, x)
        return np.triu(M) + np.triu(M, 1).T

    dM = np.array([(mass(q + h * e) - mass(q - h * e)) / (2 * h) for e in np.eye(7)])  # dM[a][b, c] = dM_bc/dq_a
    # G[i, j, k] = 1/2 (dM_ik/dq_j + dM_ij/dq_k - dM_jk/dq_i)
    G = 0.5 * (dM.transpose(1, 0, 2) + dM.transpose(1, 2, 0) - dM)
    return np.einsum("ijk,j->ik", G, dq)


def test_eq24_feedforward_matches_pinocchio():
    """varimp_math feedforward (vi_panda_task_feedforward: Lambda a_d + mu v_d, mu v_d = Lambda (J M^-1 C - Jdot) Jbar
    v_d) against pinocchio's M, TCP Jacobian and its time variation, with the Christoffel C from pinocchio's M by
    differences; C(q, dq) dq also against pinocchio's RNEA (its velocity product)."""
    rng = np.random.default_rng(21)
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    rows = [
        np.concatenate(
            [
                q0 + rng.uniform(-0.4, 0.4, 7),
                rng.uniform(-0.8, 0.8, 7),
                rng.uniform(-0.3, 0.3, 6),
                rng.uniform(-2, 2, 6),
            ]
        )
        for _ in range(40)
    ]
    rows.append(np.concatenate([q0, np.zeros(7), np.zeros(6), [0, 0, 0, 0, 0, 1.0]]))  # at rest: Lambda a_d alone
    p = subprocess.run(
        [str(MATH), "feedforward", "--tcp"],
        input="".join(" ".join(map(repr, map(float, r))) + "\n" for r in rows),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 0, p.stderr
    fid = MODEL.getFrameId("panda_tcp")
    worst = 0.0
    for r, line in zip(rows, p.stdout.splitlines()):
        q, dq, v_d, a_d = r[:7], r[7:14], r[14:20], r[20:26]
        got = np.array([float(v) for v in line.split()])
        M = pin.crba(MODEL, DATA, q)
        M = np.triu(M) + np.triu(M, 1).T
        pin.computeJointJacobians(MODEL, DATA, q)
        pin.updateFramePlacements(MODEL, DATA)
        J = pin.getFrameJacobian(MODEL, DATA, fid, pin.LOCAL_WORLD_ALIGNED)
        pin.computeJointJacobiansTimeVariation(MODEL, DATA, q, dq)
        pin.updateFramePlacements(MODEL, DATA)
        Jdot = pin.getFrameJacobianTimeVariation(MODEL, DATA, fid, pin.LOCAL_WORLD_ALIGNED)
        C = christoffel_coriolis(q, dq)
        nle = pin.rnea(MODEL, DATA, q, dq, np.zeros(7)) - pin.rnea(MODEL, DATA, q, np.zeros(7), np.zeros(7))
        assert C @ dq == pytest.approx(nle, rel=1e-6, abs=1e-8)  # the numpy Christoffel C against RNEA
        L = np.linalg.inv(J @ np.linalg.solve(M, J.T))
        Jbar = np.linalg.solve(M, J.T) @ L
        ref = L @ a_d + L @ (J @ np.linalg.solve(M, C) - Jdot) @ Jbar @ v_d
        worst = max(worst, np.abs(got - ref).max() / max(np.abs(ref).max(), 1e-3))
    print("eq. 24 feedforward worst relative", worst)
    assert worst < 1e-6, worst
