"""varimp_math mass/lambda (the firmware's Panda inertia, firmware/robot/panda_dynamics.cpp) against
pinocchio on sim_plant/models/panda.urdf (test-only reference) at 300 random configurations; a singular
configuration is refused by line."""
import subprocess

import numpy as np
import pinocchio as pin

from conftest import ROOT

MATH = ROOT / "build" / "bin" / "varimp_math"
URDF = ROOT / "sim_plant" / "models" / "panda.urdf"
Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
MODEL = pin.buildModelFromUrdf(str(URDF))
DATA = MODEL.createData()


def run(args, qs):
    p = subprocess.run([str(MATH), *args], input="".join(" ".join(repr(float(v)) for v in q) + "\n" for q in qs),
                       capture_output=True, text=True, timeout=60)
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
