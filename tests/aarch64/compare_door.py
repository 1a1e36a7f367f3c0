"""Door Case 1 in lock-step, once with the native varimp_ctrl and once with the arm64 cross build under
qemu-aarch64, against the same x86-64 plant over udp_multicast (run it in a network namespace:
tests/run_isolated.sh --netns, as make cross-aarch64 does). Prints the door metrics of both (paper 1's,
varimp_tools.experiments.door_analysis) and their differences, and how far the torques and the path diverge; writes
them as JSON. Exit status 1 if either run fails or is invalid, or a metric differs by more than 1e-9 relative.

    python tests/aarch64/compare_door.py ARM64_VARIMP_CTRL OUT_DIR
"""

import pathlib
import shutil
import sys
import time
import tomllib

import numpy as np

from varimp_tools import logged_run, run_log, strict_json
from varimp_tools.experiments import door_analysis
from varimp_tools.experiments.door_plan import DoorRun

HERE = pathlib.Path(__file__).resolve().parent
SCENE = HERE.parent / "m7" / "door_case1.scene.toml"
CONFIG = HERE.parent / "m7" / "door_case1.toml"
REL_BOUND = 1e-9  # the arm64 controller's door metrics against the native one's (README states it)
METRICS = (
    "e_free_rms_mm",
    "e_constrained_rms_mm",
    "F_free_rms_N",
    "F_constrained_rms_N",
    "F_constrained_peak_N",
    "opened_angle_rad",
    "tank_min_J",
)


def main():
    arm64, out = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    cfg_text = CONFIG.read_text().replace('model = "door.gmr"', f'model = "{HERE.parent / "m7" / "door.gmr"}"')
    config = out / "door_case1.ctrl.toml"
    config.write_text(cfg_text)
    cfg = tomllib.loads(cfg_text)["door"]
    scene = tomllib.loads(SCENE.read_text())
    plan = {
        "nominal_hinge_m": cfg["hinge_m"],
        "hinge_offset_m": scene["door"]["hinge_offset_m"],
        "target_rad": cfg["target_rad"],
        "max_error_m": cfg.get("max_error_m", 0.05),
        "intervention": [0.0, 0.0, 0.0],
        "runs": {},
    }
    qemu = shutil.which("qemu-aarch64") or "qemu-aarch64"
    result = {"scene": str(SCENE), "config": str(CONFIG), "runs": {}}
    for name, cmd in (("native", None), ("aarch64", [qemu, str(arm64)])):
        logs = {k: str(out / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}
        t0 = time.monotonic()
        try:
            p, c = logged_run.run_logged("udpmc:239.74.163.2:43117", SCENE, config, logs, ctrl_cmd=cmd)
        except logged_run.RunFailed as e:
            print(f"compare_door: {name}: {e}", file=sys.stderr)
            return 1
        plan["runs"][name] = DoorRun(name=name, case=1, config=str(config), scene=str(SCENE), log=logs, plant=p, ctrl=c)
        v = door_analysis.validity(plan, plan["runs"][name])
        d, _, _ = door_analysis.analyse(plan, logs)
        m = door_analysis.metrics(d, plan)
        result["runs"][name] = {
            "wall_s": round(time.monotonic() - t0, 1),
            "valid": v["valid"],
            "invalid_reason": v["invalid_reason"],
            "metrics": {k: m[k] for k in METRICS},
        }
    tm = {n: run_log.read_run(plan["runs"][n].log) for n in ("native", "aarch64")}
    n = min(len(tm["native"][0]["seq"]), len(tm["aarch64"][0]["seq"]))
    tau = np.abs(tm["native"][0]["tau_cmd_Nm"][:n] - tm["aarch64"][0]["tau_cmd_Nm"][:n])
    first = int(np.argmax(tau.max(axis=1) > 0)) if tau.max() > 0 else None
    path = np.linalg.norm(tm["native"][1]["O_p_TCP_m"][:n] - tm["aarch64"][1]["O_p_TCP_m"][:n], axis=1)
    a, b = result["runs"]["native"]["metrics"], result["runs"]["aarch64"]["metrics"]
    result["difference"] = {k: b[k] - a[k] for k in METRICS}
    result["torque"] = {
        "steps": n,
        "bit_identical_steps": int(np.sum(tau.max(axis=1) == 0)),
        "first_differing_step": first,
        "max_abs_diff_Nm": float(tau.max()),
    }
    result["tcp_path_max_diff_m"] = float(path.max())
    strict_json.write(out / "compare.json", result)
    print(f"door Case 1, lock-step, native x86-64 vs arm64 (qemu-aarch64) controller, {n} steps:")
    for k in METRICS:
        print(f"  {k:24s} native {a[k]:12.6f}   arm64 {b[k]:12.6f}   difference {b[k] - a[k]:+.3e}")
    t = result["torque"]
    print(
        f"  torques: {t['bit_identical_steps']} of {n} steps bit-identical"
        + (f", first difference at step {first}, largest {t['max_abs_diff_Nm']:.3e} Nm" if first is not None else "")
        + f"; TCP paths within {result['tcp_path_max_diff_m']:.3e} m; wall {result['runs']['native']['wall_s']} s "
        f"native, "
        f"{result['runs']['aarch64']['wall_s']} s arm64 under QEMU"
    )
    off = [k for k in METRICS if abs(b[k] - a[k]) > REL_BOUND * max(abs(a[k]), 1e-12)]
    if off:
        print(f"compare_door: metrics differ by more than {REL_BOUND:g} relative: {', '.join(off)}", file=sys.stderr)
    ok = all(r["valid"] for r in result["runs"].values()) and not off
    if not all(r["valid"] for r in result["runs"].values()):
        print(
            "compare_door: a run is invalid: "
            + "; ".join(f"{k}: {r['invalid_reason']}" for k, r in result["runs"].items() if not r["valid"]),
            file=sys.stderr,
        )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
