"""The plant's physics on both of its engines (varimp_plant --engine ode|mujoco), each against a hand computation:
the free arm under the open-loop torques of the bench's anchors (tests/bench/bench_anchors.py) on both engines
alike; joint friction; the door's hinge friction and closing spring; the grasp's compliance (and the rigid grasp);
the surface contact's wrench reaching the arm. Each run is the plant's own body (bus/plant_body.hpp: sense, the
guard's torque on top of gravity compensation and friction, the engine's step) through tests/plant/plant_probe.
Gravity, one-step accelerations, a passive swing and joint 6 through pi on both engines: tests/py/test_plant.py."""

import subprocess

import numpy as np
import pinocchio as pin
import pytest

from conftest import ENGINES, PLANT_PROBE, ROOT, URDF, plant_probe

Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
DT = 1e-3


def plant(engine, scene_path, steps, held=False, tau=np.zeros(7)):
    """The plant body on the scene for `steps` 1 ms steps under motor torque tau: a dict of what it reports."""
    (v,) = plant_probe(
        [f"scene {scene_path}\n", f"plant {steps} {int(held)} " + " ".join(repr(float(x)) for x in tau) + "\n"], engine
    )
    return {"q": v[:7], "dq": v[7:14], "door": v[14], "door_rate": v[15], "grasp_N": v[16:19], "contact0": v[19:25]}


def scene(tmp_path, text, name="scene.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def door_scene(tmp_path, grasp="none", friction=0.0, spring=0.0, opening_Nm=0.0, k=1000.0, c=30.0):
    """A door of radius 0.3 m and 3 kg on its nominal hinge, opened by a torque on it from t = 0 (the intervention's
    torque, negative: with the opening), nothing else acting."""
    return scene(
        tmp_path,
        f"""[scene]
kind = "door"
duration_s = 10.0
[door]
radius_m = 0.3
mass_kg = 3.0
friction_Nm = {friction!r}
spring_Nm_rad = {spring!r}
hinge_offset_m = [0.0, 0.0]
grasp = "{grasp}"
grasp_stiffness_N_m = {k!r}
grasp_damping_Ns_m = {c!r}
[door.intervention]
torque_Nm = {-opening_Nm!r}
start_s = 0.0
end_s = 100.0
""",
    )


R_DOOR, M_DOOR = 0.3, 3.0
I_HINGE = M_DOOR * R_DOOR**2 / 3 + 1e-4  # the rod about its end (door.cpp: about its centre + 1e-4, moved)


def test_the_free_arm_runs_alike_on_both_engines():
    """5 s of the anchors' torques from rest without gravity: the joint trajectories within 1e-4 rad of each other."""
    amp = [0.1, 0.1, 0.05, 0.05, 0.005, 0.005, 0.002]
    freq = [0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.7]
    line = "torques 5000 0 " + " ".join(repr(float(x)) for x in [*Q0, *amp, *freq]) + "\n"
    ode, mujoco = (plant_probe([line], e)[0] for e in ENGINES)
    at_1s, at_5s = np.abs(ode[:7] - mujoco[:7]).max(), np.abs(ode[7:14] - mujoco[7:14]).max()
    moved = np.abs(ode[7:14] - Q0).max()
    print(
        f"free arm, ODE vs MuJoCo: {at_1s:.1e} rad after 1 s, {at_5s:.1e} rad after 5 s (joints moved {moved:.2f} rad)"
    )
    assert moved > 0.2  # the torques do move the arm
    assert at_5s < 1e-4


@pytest.mark.parametrize("engine", ENGINES)
def test_viscous_joint_friction_sets_the_wrist_speed(engine, tmp_path):
    """A constant torque on joint 7 against its viscous friction b: the joint's speed settles at tau / b."""
    path = scene(tmp_path, '[scene]\nkind = "free"\n[friction]\nmodel = "viscous"\n')
    tau = np.zeros(7)
    tau[6] = 0.03
    r = plant(engine, path, 1500, tau=tau)
    print(f"{engine}: joint 7 at {r['dq'][6]:.5f} rad/s, tau / b = {0.03 / 0.3:.5f}")
    assert r["dq"][6] == pytest.approx(0.03 / 0.3, rel=1e-2)


@pytest.mark.parametrize("engine", ENGINES)
def test_hinge_friction_holds_below_and_slips_above(engine, tmp_path):
    """Coulomb friction F at the hinge: a torque below it does not move the door, one above it accelerates the door
    at (tau - F) / I: angle (tau - F) t^2 / (2 I) after t."""
    below = plant(engine, door_scene(tmp_path, friction=0.2, opening_Nm=0.1), 500)
    above = plant(engine, door_scene(tmp_path, friction=0.2, opening_Nm=1.0), 500)
    expect = 0.5 * (1.0 - 0.2) / I_HINGE * 0.5**2
    print(f"{engine}: held {below['door']:.2e} rad; slipping {above['door']:.5f} rad, hand computation {expect:.5f}")
    assert abs(below["door"]) < 1e-4
    assert above["door"] == pytest.approx(expect, rel=1e-2)


@pytest.mark.parametrize("engine", ENGINES)
def test_the_closing_spring_swings_the_door_about_its_balance(engine, tmp_path):
    """A constant opening torque tau against the spring kappa, from rest at 0: theta(t) = tau / kappa (1 - cos w t),
    w = sqrt(kappa / I)."""
    tau, kappa = 0.5, 2.0
    w = np.sqrt(kappa / I_HINGE)
    path = door_scene(tmp_path, spring=kappa, opening_Nm=tau)
    for t in (0.3, np.pi / w, 1.0):
        got = plant(engine, path, round(t / DT))["door"]
        expect = tau / kappa * (1 - np.cos(w * round(t / DT) * DT))
        print(f"{engine}: t = {t:.3f} s: {got:.5f} rad, hand computation {expect:.5f}")
        assert got == pytest.approx(expect, abs=0.01 * tau / kappa)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("grasp", ["compliant", "rigid"])
def test_the_grasp_holds_the_door_with_its_stiffness(engine, grasp, tmp_path):
    """The braked hand holds the handle against an opening torque tau: the handle pulls on the hand with tau / r
    across the panel (along x: closed, the panel runs along y), and the compliant grasp gives by d = F / k, the door
    by theta = tau / (k r^2), pulling only across the panel; rigid, the door does not move. (A rigid grasp on a
    braked arm closes a rigid loop through the hinge: the pull along the panel and up is any the solver picks, only
    the pull across it is set by the torque.)"""
    tau, k = 3.0, 1000.0
    r = plant(engine, door_scene(tmp_path, grasp=grasp, opening_Nm=tau, k=k), 2000, held=True)
    f = r["grasp_N"]
    expect = tau / (k * R_DOOR**2) if grasp == "compliant" else 0.0
    print(f"{engine}, {grasp}: F {f.round(4)} N (tau / r {tau / R_DOOR:.4f}); door {r['door']:.5f} rad ({expect:.5f})")
    assert abs(f[0]) == pytest.approx(tau / R_DOOR, rel=1e-2)
    if grasp == "compliant":
        assert np.abs(f[1:]).max() < 0.03 * abs(f[0])
    assert r["door"] == pytest.approx(expect, abs=0.01 * tau / (k * R_DOOR**2))


@pytest.mark.parametrize("engine", ENGINES)
def test_the_surface_contact_pushes_the_arm_through_the_tcp(engine, tmp_path):
    """The tool starts 2 mm inside a flat surface: the scene's normal force k delta at the TCP, and the arm's first
    step's accelerations are pinocchio's for that force through the TCP's Jacobian (gravity compensated)."""
    k, delta = 20000.0, 0.002
    path = scene(
        tmp_path,
        f"""[scene]
kind = "carving"
[friction]
model = "off"
[contact]
stiffness_N_m = {k!r}
offset_m = {delta!r}
roughness_m = 0.0
tool_amplitude_N = 0.0
[human]
source = "none"
""",
    )
    r = plant(engine, path, 1)
    np.testing.assert_allclose(r["contact0"], [0, 0, k * delta, 0, 0, 0], atol=1e-9)
    model = pin.buildModelFromUrdf(str(URDF))
    model.gravity.linear[:] = 0.0
    data = model.createData()
    frame = model.getFrameId("panda_tcp")
    J = pin.computeFrameJacobian(model, data, Q0, frame, pin.LOCAL_WORLD_ALIGNED)
    expect = pin.aba(model, data, Q0, np.zeros(7), J[:3].T @ r["contact0"][:3])
    err = np.abs(r["dq"] / DT - expect).max()
    print(f"{engine}: contact {k * delta:.1f} N; first-step accelerations within {err:.1e} rad/s^2 of pinocchio's")
    assert np.abs(expect).max() > 1.0 and err < 1e-4


PLANT = ROOT / "build" / "bin" / "varimp_plant"


def test_the_engine_is_chosen_by_name_and_its_world_can_be_printed(tmp_path):
    """--engine refuses an unknown name; --engine-xml prints the MJCF the MuJoCo engine builds for a scene, which
    MuJoCo's own Python bindings load with the URDF's link masses (as pinocchio reads them) and the door's."""
    import mujoco

    bad = subprocess.run([str(PLANT), "--can", "shm:noengine", "--engine", "bullet"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--engine bullet: not an engine (ode, mujoco)" in bad.stderr
    ode = subprocess.run([str(PLANT), "--engine-xml"], capture_output=True, text=True)
    assert ode.returncode == 2 and "--engine-xml: needs --engine mujoco" in ode.stderr
    door = door_scene(tmp_path, grasp="rigid")
    out = subprocess.run(
        [str(PLANT), "--engine", "mujoco", "--engine-xml", "--scene", str(door)], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    m = mujoco.MjModel.from_xml_string(out.stdout)
    ref = pin.buildModelFromUrdf(str(URDF))
    np.testing.assert_allclose(m.body_mass[1:8], [ref.inertias[i].mass for i in range(1, 8)], rtol=1e-12)
    assert m.body_mass[8] == M_DOOR and m.neq == 1 and m.nv == 8


def test_mujoco_refuses_a_grasp_spring_its_step_cannot_carry(tmp_path):
    """The MuJoCo engine's compliant grasp is an explicit spring: one too stiff and damped for the step at the least
    effective mass at the grasp is refused at the start, naming the keys (ODE integrates it implicitly: it runs)."""
    stiff = door_scene(tmp_path, grasp="compliant", k=1e6, c=1e4)
    (ok,) = plant_probe([f"scene {stiff}\n", "plant 10 1 0 0 0 0 0 0 0\n"], "ode")
    assert np.isfinite(ok).all()
    p = subprocess.run(
        [str(PLANT_PROBE), str(URDF)],
        input=f"engine mujoco\nscene {stiff}\nplant 10 1 0 0 0 0 0 0 0\n",
        capture_output=True,
        text=True,
    )
    assert p.returncode == 1
    assert "door.grasp_stiffness_N_m = 1000000, door.grasp_damping_Ns_m = 10000" in p.stderr
    assert "must be below 2" in p.stderr and "--engine ode" in p.stderr
