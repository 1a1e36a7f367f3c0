"""Plant anchors: the same URDF (sim_plant/models/panda.urdf) stepped by our ODE plant, by MuJoCo (its URDF
import) and by pinocchio (ABA, test-only), from rest at the same posture under the same open-loop torque
sequence, tau_i(t) = a_i cos(2 pi f_i t) [Nm] (a cosine: from rest the joints oscillate about q0
instead of drifting off), 1 ms steps, 5 s, without gravity: steps per second of each
and how far each one's joint trajectory lies from ours after 1 s and 5 s. Without gravity, because an
open-loop torque sequence cannot hold the arm up: under gravity it falls within a second, into its joint
limits (which ODE enforces and the others here do not) and chaotically, and the comparison would measure
that; the same arm with perfect gravity compensation moves as it does here. Writes out/bench/plant_anchors.json.

    python tests/bench/bench_anchors.py OUT.json

Integrators: ours is ODE's first-order semi-implicit step (dWorldStep), MuJoCo's default semi-implicit
Euler, pinocchio here semi-implicit Euler on ABA's accelerations (v += a dt, q += v dt). MuJoCo's and
pinocchio's loops run in Python (one call per step), ours in C++: compare their steps/s with that in mind.
MuJoCo's joint limits are switched off; the run stays within them (max_excursion_from_q0_rad)."""

import pathlib
import subprocess
import sys
import time

import numpy as np

from varimp_tools import strict_json

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "sim_plant" / "models" / "panda.urdf"
Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
AMP = np.array([0.1, 0.1, 0.05, 0.05, 0.005, 0.005, 0.002])
FREQ = np.array([0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.7])
DT, STEPS = 1e-3, 5000


def torque(k):
    return AMP * np.cos(2.0 * np.pi * FREQ * (DT * k))


def pinocchio_model():
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(URDF))
    return pin, model, model.createData()


def ours():
    line = " ".join(repr(float(x)) for x in [STEPS, 0.0, *Q0, *AMP, *FREQ])
    out = subprocess.run(
        [str(ROOT / "build" / "tests" / "plant_probe"), str(URDF)],
        input=f"torques {line}\n",
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    v = np.array([float(x) for x in out])
    return v[:7], v[7:14], float(v[14])


def mujoco_run():
    import mujoco

    mujoco.set_mju_user_warning(
        lambda text: print(f"bench_anchors: MuJoCo: {text}", file=sys.stderr)
    )  # not MUJOCO_LOG.TXT in the CWD
    m = mujoco.MjModel.from_xml_path(str(URDF))
    m.opt.timestep = DT
    m.opt.gravity[:] = 0.0
    m.jnt_limited[:] = 0
    d = mujoco.MjData(m)
    d.qpos[:] = Q0
    t0 = time.perf_counter()
    for k in range(STEPS):
        d.qfrc_applied[:] = torque(k)
        mujoco.mj_step(m, d)
        if k + 1 == 1000:
            q1 = d.qpos.copy()
    sps = STEPS / (time.perf_counter() - t0)
    # an unstable step (NaN, Inf or a huge acceleration) makes MuJoCo reset the state and go on: a number from
    # such a run anchors nothing
    bad = {
        w.name: d.warning[w].number
        for w in mujoco.mjtWarning.__members__.values()
        if w != mujoco.mjtWarning.mjNWARNING and d.warning[w].number
    }
    if bad:
        raise SystemExit(f"bench_anchors: MuJoCo warned during the run: {bad}")
    return q1, d.qpos.copy(), sps, mujoco.__version__


def pinocchio_run():
    pin, model, data = pinocchio_model()
    model.gravity.linear[:] = 0.0
    q, v = Q0.copy(), np.zeros(7)
    t0 = time.perf_counter()
    for k in range(STEPS):
        a = pin.aba(model, data, q, v, torque(k))
        v = v + a * DT
        q = q + v * DT
        if k + 1 == 1000:
            q1 = q.copy()
    return q1, q, STEPS / (time.perf_counter() - t0), pin.__version__


def main():
    out = pathlib.Path(sys.argv[1])
    q1_ours, q5_ours, sps_ours = ours()
    res = {
        "benchmark": "plant_anchors",
        "urdf": str(URDF.relative_to(ROOT)),
        "q0_rad": Q0.tolist(),
        "dt_s": DT,
        "steps": STEPS,
        "torque": "a cos(2 pi f t)",
        "gravity_m_s2": 0.0,
        "a_Nm": AMP.tolist(),
        "f_Hz": FREQ.tolist(),
        "ours_ode": {
            "steps_per_s": sps_ours,
            "q_1s_rad": q1_ours.tolist(),
            "q_5s_rad": q5_ours.tolist(),
            "max_excursion_from_q0_rad": float(np.max(np.abs(q5_ours - Q0))),
        },
    }
    for name, run in (("mujoco", mujoco_run), ("pinocchio", pinocchio_run)):
        q1, q5, sps, version = run()
        res[name] = {
            "version": version,
            "steps_per_s_python_loop": round(sps, 1),
            "q_1s_rad": q1.tolist(),
            "q_5s_rad": q5.tolist(),
            "max_abs_diff_from_ours_1s_rad": float(np.max(np.abs(q1 - q1_ours))),
            "max_abs_diff_from_ours_5s_rad": float(np.max(np.abs(q5 - q5_ours))),
        }
    res["mujoco_vs_pinocchio_5s_rad"] = float(
        np.max(np.abs(np.array(res["mujoco"]["q_5s_rad"]) - np.array(res["pinocchio"]["q_5s_rad"])))
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    strict_json.write(out, res)
    print(
        f"plant anchors: ours {sps_ours:.0f} steps/s (C++); "
        + "; ".join(
            f"{n} {res[n]['steps_per_s_python_loop']:.0f} steps/s (Python loop), |q - ours| "
            f"{res[n]['max_abs_diff_from_ours_1s_rad']:.2e} rad "
            f"at 1 s, {res[n]['max_abs_diff_from_ours_5s_rad']:.2e} at 5 s"
            for n in ("mujoco", "pinocchio")
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
