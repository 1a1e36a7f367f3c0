"""The plant built from sim_plant/models/panda.urdf, on each of its engines (ODE and MuJoCo), against pinocchio
(test-only reference): gravity torques and one-step accelerations at 100 random configurations; energy of a
passive swing; a gravity-compensated arm at rest; joint 6 through pi; bad URDFs refused by element; the
controller's joint-limit tables (firmware/robot/panda_limits.c) equal the URDF's. The scene's physics on both
engines: tests/py/test_engines.py."""

import subprocess

import numpy as np
import pinocchio as pin
import pytest

from conftest import ENGINES, ROOT, URDF, plant_probe
from varimp_tools import panda

PLANT = ROOT / "build" / "bin" / "varimp_plant"
Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
MODEL = pin.buildModelFromUrdf(str(URDF))


def fmt(*arrays):
    return " ".join(repr(float(v)) for a in arrays for v in np.atleast_1d(a))


def test_controller_limit_tables_equal_the_urdf():
    """The controller's limits (declared/panda.toml, generated into firmware's robot/panda_declared.h) are the URDF's
    as pinocchio reads it."""
    joints = [MODEL.joints[i] for i in range(1, MODEL.njoints)]
    assert len(joints) == panda.DOF == 7
    np.testing.assert_allclose(panda.Q_MIN_RAD, MODEL.lowerPositionLimit, atol=1e-12)
    np.testing.assert_allclose(panda.Q_MAX_RAD, MODEL.upperPositionLimit, atol=1e-12)
    np.testing.assert_allclose(panda.DQ_MAX_RAD_S, MODEL.velocityLimit, atol=1e-12)
    np.testing.assert_allclose(panda.TAU_MAX_NM, MODEL.effortLimit, atol=1e-12)


def test_the_pace_is_a_non_negative_factor():
    for bad in ("-1", "nan", "x"):
        out = subprocess.run(
            [str(PLANT), "--can", "shm:nopace", "--lockstep", "--pace", bad], capture_output=True, text=True
        )
        assert out.returncode == 2 and "--pace" in out.stderr, (bad, out.stderr)


def test_model_matches_the_reference_masses():
    assert MODEL.nq == 7
    assert sum(MODEL.inertias[i].mass for i in range(1, 8)) == pytest.approx(16.822, abs=5e-4)
    out = subprocess.run([str(PLANT), "--urdf", str(URDF)], capture_output=True, text=True)
    assert out.returncode == 0 and '"dof": 7' in out.stdout and '"moving_mass_kg": 16.822' in out.stdout


@pytest.mark.parametrize("engine", ENGINES)
def test_gravity_and_one_step_accelerations_match_pinocchio(engine):
    rng = np.random.default_rng(7)
    qs = rng.uniform(Q_MIN, Q_MAX, size=(100, 7))
    g_out = plant_probe([f"gravity {fmt(q)}\n" for q in qs])
    data = MODEL.createData()
    g_ref = np.array([pin.computeGeneralizedGravity(MODEL, data, q).copy() for q in qs])
    g_err = np.abs(np.array(g_out) - g_ref).max()
    # random torques about the holding torque (10 Nm on the big joints, 2 Nm on the wrist): accelerations
    # up to a few hundred rad/s^2; and the Panda's full torque range, where they reach ~1e4 rad/s^2 and
    # the step's own O(dt) error (ODE's implicit gyroscopic term) shows at 1 ms
    scale = np.array([10, 10, 10, 10, 2, 2, 2])
    moderate = g_ref + rng.uniform(-1, 1, size=(100, 7)) * scale
    full = rng.uniform(-1, 1, size=(100, 7)) * np.array([87, 87, 87, 87, 12, 12, 12])
    errs = {}
    for name, taus, dt in (
        ("moderate, 1 ms", moderate, 1e-3),
        ("full range, 1 ms", full, 1e-3),
        ("full range, 0.1 ms", full, 1e-4),
    ):
        out = plant_probe([f"accel {dt} {fmt(q, t)}\n" for q, t in zip(qs, taus)], engine)
        errs[name] = max(np.abs(a - pin.aba(MODEL, data, q, np.zeros(7), t)).max() for q, t, a in zip(qs, taus, out))
    print(
        f"{engine}: gravity max error {g_err:.2e} Nm; one-step acceleration max error "
        + ", ".join(f"{k}: {v:.1e} rad/s^2" for k, v in errs.items())
    )
    assert g_err < 1e-6
    assert errs["moderate, 1 ms"] < 1e-4 and errs["full range, 0.1 ms"] < 1e-4


@pytest.mark.parametrize("engine", ENGINES)
def test_passive_swing_energy_and_a_compensated_arm_at_rest(engine):
    gentle = [0.0, 3.0, 0.0, -0.15, 0.0, 0.2, 0.0]  # hanging down, a little off its rest
    home = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
    swing_1ms, swing_01ms, hold_home, hold_other = plant_probe(
        [
            f"swing 0.001 5 {fmt(gentle)}\n",
            f"swing 0.0001 5 {fmt(gentle)}\n",
            f"hold 10 {fmt(home)}\n",
            "hold 10 0.5 0.2 -0.3 -1.5 0.4 2.5 -0.5\n",
        ],
        engine,
    )
    loss_1ms = swing_1ms[1] / swing_1ms[0]
    loss_01ms = swing_01ms[1] / swing_01ms[0]
    print(
        f"{engine}: passive swing over 5 s: peak KE {swing_1ms[0]:.2f} J; largest |E - E0| {100 * loss_1ms:.2f} % of "
        f"it at 1 ms, {100 * loss_01ms:.2f} % at 0.1 ms"
    )
    # first-order steps both: ODE's dWorldStep drifts 1.6 % at 1 ms, MuJoCo's semi-implicit Euler 3.1 % (its own
    # energy, mjENBL_ENERGY, says the same); a tenth of the step cuts either by more than 5
    assert loss_1ms < {"ode": 0.03, "mujoco": 0.04}[engine] and loss_01ms < loss_1ms / 5
    assert swing_1ms[0] > 1.0  # it did swing
    print(f"gravity-compensated arm at rest for 10 s: drift {hold_home[0]:.1e} and {hold_other[0]:.1e} rad")
    assert hold_home[0] < 1e-5 and hold_other[0] < 1e-5


@pytest.mark.parametrize("engine", ENGINES)
def test_joint6_crosses_pi_without_a_jump(engine):
    ((step_max, q6_end),) = plant_probe(["cross6 0.6 0.2 0 -0.3 0 -2.2 0 3.0 0.785\n"], engine)
    assert q6_end > np.pi + 0.05 and step_max < 0.01


def bad_urdf(tmp_path, old, new, count=1):
    text = URDF.read_text()
    assert old in text
    p = tmp_path / "bad.urdf"
    p.write_text(text.replace(old, new, count))
    return p


@pytest.mark.parametrize(
    "old, new, why",
    [
        (
            '<limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>',
            "",
            "Joint [panda_joint1] is of type REVOLUTE but it does not specify limits",
        ),  # urdfdom's own words
        ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 2"/>', "<axis> is not a unit vector"),
        ('ixx="0.70337"', 'ixx="-0.70337"', "link 'panda_link1': <inertia> is not positive definite"),
        ('<mass value="4.970684"/>', '<mass value="0"/>', "link 'panda_link1': a moving link needs a positive <mass>"),
        ('<link name="panda_tcp"/>', '<link name="panda_tool"/>', "not a valid URDF"),
        ("</robot>", "<bad", "not a valid URDF"),
    ],
)
def test_bad_urdfs_are_refused_by_element(tmp_path, old, new, why):
    path = bad_urdf(tmp_path, old, new)
    out = subprocess.run([str(PLANT), "--urdf", str(path)], capture_output=True, text=True)
    assert out.returncode == 1 and str(path) in out.stderr and why in out.stderr, out.stderr
