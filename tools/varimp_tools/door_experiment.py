"""Paper 1's door experiment (Section III): the three impedance cases on the same door, whose hinge sits
off its nominal place, plus the external-intervention run; each run logged to an LCM log file, every
number and figure made from the logs.

    python -m varimp_tools.door_experiment run    --scene sim_plant/scenes/door.toml --out out/door --can URI
    python -m varimp_tools.door_experiment report --out out/door

`run` talks CAN: on vcan0 it runs inside tests/run_isolated.sh (User-Mode Linux where the kernel has no
CAN), as `make demo` does; udp_multicast needs a network namespace. Telemetry and ground truth go
straight into LCM log files (file:// URLs), so nothing is lost when the CPU is busy. The controller is told only the nominal door (hinge
where the start TCP's handle would put it, the scene's radius); the scene's hinge offset is the
uncertainty. The demonstrations are synthesised for that nominal door and the GMM trained on them
(varimp_tools.teach). Case 2's scale and Case 3's constant CDS follow paper 1's rules: the scale keeps the
mean stiffness-ellipse area in the x-y plane along the planned path equal to Case 1's, and Case 3 uses
Case 1's CDS at the start."""
import argparse
import json
import math
import pathlib
import subprocess
import sys
import time
import tomllib

import numpy as np
import tomli_w

from varimp_tools import add_version, demonstrations, locations, protocol, run_validity, strict_json, view
from varimp_tools.experiments import paper1_claims, registry, stats
from varimp_tools.logged_run import RunFailed, run_logged
from varimp_tools.progress import Progress
from varimp_tools.run_log import LogError, read_run, select_rows

TANK_DEPLETED = protocol.values(run_validity.DB, "CtrlStatus", "Status")["TANK_DEPLETED"]

RUNS = {"case1": 1, "case2": 2, "case3": 3, "intervention": 1}
# Paper 1: "The door opening task lasted 10 s, starting and ending at 17 s and 27 s respectively." Here the opening
# begins OPEN_START_S after the start (the approach's settle and the grasp: door.settle_s + door.grasp_s and a step).
OPEN_S, OPEN_START_S = 10.0, 0.75
# The intervention is a force at the handle [N] resisting the opening over a window: someone holding the door. A
# force, not a hinge torque, so that it means the same to the arm on any door (the torque is F times the real
# door's radius); 50 N is more than the arm's compliance along the arc yields before its planner waits (stiffness
# ~800 N/m times the 5 cm rule: ~40 N), so the robot is held and waits, as in paper 1's Fig. 5c. Paper 1 gives the
# intervention's times ("at around 11 s and 27 s") but not that run's opening, so the window keeps its place in the
# opening: from 55 % of the planned opening, for 2 s.
INTERVENTION_N, INTERVENTION_AT, INTERVENTION_S = 50.0, 0.55, 2.0


def default_intervention(open_s):
    t0 = OPEN_START_S + INTERVENTION_AT * open_s
    return (INTERVENTION_N, round(t0, 3), round(t0 + INTERVENTION_S, 3))


def fail(msg):
    print(f"door_experiment: {msg}", file=sys.stderr)
    sys.exit(1)


def run_tool(args, text=None):
    p = subprocess.run(args, input=text, capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"{' '.join(map(str, args))}: {p.stderr.strip()}")
    return p.stdout


def resolved_scene(scene):
    """The scene as the plant reads it (every key, defaults filled in)."""
    text = run_tool([str(locations.program("varimp_plant")), "--scene", str(scene), "--check"])
    s = tomllib.loads(text)
    if s["scene"]["kind"] != "door":
        fail(f"{scene}: scene.kind must be \"door\", is \"{s['scene']['kind']}\"")
    return s


def start_tcp(q0):
    out = run_tool([str(locations.program("varimp_math")), "fk", "--tcp"], " ".join(map(repr, q0)) + "\n").split()
    return np.array([float(v) for v in out[:3]])


def handle(hinge, R, theta, z):
    return np.array([hinge[0] - R * math.sin(theta), hinge[1] - R * math.cos(theta), z])


def gmr_cds(model, points):
    out = run_tool([str(locations.program("varimp_math")), "gmr", "--model", str(model)],
                   "".join(" ".join(repr(float(v)) for v in p) + "\n" for p in points))
    return [np.array([float(v) for v in line.split()]).reshape(3, 3) for line in out.splitlines()]


def lqr_K(cds_list, r):
    text = "".join(" ".join(repr(float(c[i, j])) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))) + "\n" for c in cds_list)
    out = run_tool([str(locations.program("varimp_math")), "lqr", "--r", repr(r), "--dt", "0.001"], text)
    return [np.array([float(v) for v in line.split()[:9]]).reshape(3, 3) for line in out.splitlines()]


def write_config(path, values):
    """A controller config from {"table.key": value} (numpy arrays as flat lists)."""
    tables = {}
    for key, v in values.items():
        table, name = key.split(".")
        tables.setdefault(table, {})[name] = [float(x) for x in np.ravel(v)] if isinstance(v, (list, tuple, np.ndarray)) else v
    path.write_text(tomli_w.dumps(tables))


def xy_ratio(c):
    """Major over minor axis of a CDS's x-y block (1: isotropic in the plane)."""
    w = np.linalg.eigvalsh(np.asarray(c)[:2, :2])
    return float(w[1] / w[0])


def major_to_panel_deg(c, theta):
    """Angle [deg, 0..90] between a CDS's x-y major axis and the nominal panel at opening angle theta."""
    w, V = np.linalg.eigh(np.asarray(c)[:2, :2])
    panel = np.array([math.sin(theta), math.cos(theta)])      # handle -> hinge
    return float(math.degrees(math.acos(min(1.0, abs(float(V[:, 1] @ panel))))))


def prepare(a):
    """Scene, nominal door, model and the four runs' configs and scenes, written under out/."""
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    s = resolved_scene(a.scene)
    door = s["door"]
    R, target = door["radius_m"], math.radians(a.opening_deg)
    tcp = start_tcp(s["arm"]["q0_rad"])
    hinge = np.array([tcp[0], tcp[1] + R])          # nominal: the closed handle at the start TCP
    model = pathlib.Path(a.model) if a.model else out / "teach" / "model.gmr"
    if not a.model:
        run_tool([sys.executable, "-m", "varimp_tools.teach", "--out", str(out / "teach"), "--quiet",
                  "--hinge", repr(float(hinge[0])), repr(float(hinge[1])), "--door-radius", repr(float(R)),
                  "--handle-height", repr(float(tcp[2])), "--opening-deg", repr(a.opening_deg), "--duration", repr(a.open_s),
                  *demonstrations.person_argv(a)])
    thetas = np.linspace(0.0, target, 60)
    path = [handle(hinge, R, th, tcp[2]) for th in thetas]
    cds = gmr_cds(model, path)
    K1 = lqr_K(cds, a.r)
    area1 = np.mean([np.linalg.det(k[:2, :2]) for k in K1])
    scale = math.sqrt(area1 / np.mean([np.linalg.det(c[:2, :2]) for c in cds]))
    base = {"controller.mode": "door", "door.hinge": a.hinge, "door.model": str(model.resolve()), "door.hinge_m": hinge[:2],
            "door.handle_z_m": float(tcp[2]), "door.radius_m": float(R), "door.target_rad": target, "door.open_s": a.open_s,
            "door.r": a.r, "door.scale": scale, "door.case3_cds": cds[0], "door.law": a.law}
    plan = {"hinge_planner": a.hinge, "law": a.law, "open_s": a.open_s, "grasp": door["grasp"],
            "grasp_stiffness_N_m": door["grasp_stiffness_N_m"], "grasp_damping_Ns_m": door["grasp_damping_Ns_m"],
            "nominal_hinge_m": hinge[:2].tolist(), "radius_m": R, "handle_z_m": float(tcp[2]), "target_rad": target,
            "hinge_offset_m": door["hinge_offset_m"], "case2_scale": scale, "case3_cds": cds[0].tolist(),
            "intervention": list(a.intervention), "door_friction_Nm": door["friction_Nm"],
            "cds_xy_ratio_span": [float(min(xy_ratio(c) for c in cds)), float(max(xy_ratio(c) for c in cds))],
            "cds_xy_ratio": [xy_ratio(c) for c in cds],
            "cds_major_to_panel_deg": [major_to_panel_deg(c, th) for c, th in zip(cds, thetas)],
            "demonstrator": None if a.model else {"height_m": a.height, "front_m": a.front, "lateral_m": a.lateral,
                                                  "swivel_deg": a.swivel_deg, "handle_above_floor_m": a.handle_above_floor},
            "runs": {}}
    # paper 1: "the average stiffness along the whole path was considered as the constant stiffness in each case"
    K_c = {1: np.mean(K1, axis=0), 2: scale * np.mean(cds, axis=0), 3: lqr_K([cds[0]], a.r)[0]}
    plan["K_c_N_m"] = {str(c): K.tolist() for c, K in K_c.items()}
    for name, case in RUNS.items():
        if name not in a.runs:
            continue
        cfg = out / f"{name}.ctrl.toml"
        write_config(cfg, {**base, "door.case": case, "door.K_c_N_m": 0.5 * (K_c[case] + K_c[case].T)})
        scene = json.loads(json.dumps(s))  # deep copy of the resolved scene
        if name == "intervention":
            force, t0, t1 = a.intervention
            real_radius = float(np.linalg.norm(tcp[:2] - (hinge + np.array(door["hinge_offset_m"]))))
            scene["door"]["intervention"] = {"torque_Nm": force * real_radius, "start_s": t0, "end_s": t1}
        scene_path = out / f"{name}.scene.toml"
        scene_path.write_text(tomli_w.dumps(scene))
        plan["runs"][name] = {"case": case, "config": str(cfg), "scene": str(scene_path),
                              "log": {k: str(out / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}}
    # the thresholds the controller applied, as it resolved its config (every case shares them)
    cfg = tomllib.loads(run_tool([str(locations.program("varimp_ctrl")), "--config", plan["runs"]["case1"]["config"], "--check"]))["door"]
    plan.update({"tank_T_low_J": cfg["tank_T_low_J"], "tank_T0_J": cfg["tank_T0_J"], "max_error_m": cfg["max_error_m"],
                 "still_speed_m_s": cfg["still_speed_m_s"]})
    strict_json.write(out / "plan.json", plan)
    return plan


def cmd_run(a):
    plan = prepare(a)
    bar = Progress(len(plan["runs"]), "run", "door runs")
    for name, run in plan["runs"].items():
        t0 = time.monotonic()
        try:
            run["plant"], run["ctrl"] = run_logged(a.can, run["scene"], run["config"], run["log"], ("--duration-s", repr(a.duration_s)))
        except RunFailed as e:  # a program that fails makes the run invalid; the others still run
            run["run_error"] = str(e)
        run["wall_s"] = time.monotonic() - t0
        run.update(validity(plan, name))
        if a.rrd and "run_error" not in run:  # a rerun recording beside the logs (varimp-view; rerun OUT.rrd opens it)
            run["rrd"] = str(pathlib.Path(a.out) / f"{name}.rrd")
            view.record(list(run["log"].values()), run["rrd"], tomllib.loads(pathlib.Path(run["scene"]).read_text()))
        print(f"door_experiment: {name} (case {run['case']}): {run['wall_s']:.1f} s, "
              + ("valid" if run["valid"] else f"INVALID: {run['invalid_reason']}")
              + f", logs {run['log']['telemetry']}, {run['log']['ground_truth']}", flush=True)
        bar.step()
    bar.close()
    strict_json.write(pathlib.Path(a.out, "plan.json"), plan)
    return invalid_exit(plan, a.allow_invalid)


def invalid_exit(plan, allow):
    return run_validity.exit_code("door_experiment", list(plan["runs"].items()), allow)


DONE, OPEN = 4, 2  # firmware/app/door_task.h: VI_DOOR_DONE, VI_DOOR_OPEN


def opened_angle(tm, gt, at):
    """The real door's angle at the end of the opening phase (before the hand lets go) [rad]."""
    rows = np.flatnonzero((tm["state"] == OPEN) & (at >= 0))
    return float(gt["door_angle_rad"][at[rows[-1]]]) if len(rows) else float(gt["door_angle_rad"][-1])


def validity(plan, name):
    """The run's validity (varimp_tools.run_validity): the task is the door opened, the controller's door
    state machine done and the door within 5 deg of the target."""
    run = plan["runs"][name]
    if "run_error" in run:
        return {"valid": False, "invalid_reason": run["run_error"]}
    try:
        tm, gt, at = read_run(run["log"])
    except LogError as e:
        return {"valid": False, "invalid_reason": str(e)}
    angle, target = opened_angle(tm, gt, at), plan["target_rad"]
    done = int(tm["state"][-1]) == DONE and abs(angle - target) <= math.radians(5.0)
    r = run_validity.check(tm, gt, at, run.get("ctrl", {}), run.get("plant", {}),
                           (done, f"door task state {int(tm['state'][-1])} at the end ({DONE} = done), door opened to "
                                  f"{math.degrees(angle):.1f} deg of {math.degrees(target):.1f} (within 5 required)"))
    r.pop("wrench_refused_steps")
    return r


# ---- analysis: everything below reads the logs ----

def analyse(plan, name):
    """Per-step series of one run (telemetry rows answered by a ground-truth step), in the real door's
    constrained (along the panel, towards the real hinge) and free (along the arc) directions."""
    try:
        tm, gt, at = read_run(plan["runs"][name]["log"])
    except LogError as e:
        fail(str(e))
    hinge = np.array(plan["nominal_hinge_m"]) + np.array(plan["hinge_offset_m"])   # the real hinge
    ok = at >= 0
    g, t = select_rows(gt, at[ok]), select_rows(tm, ok)  # the answered steps of ground truth and telemetry
    p = t["O_p_EE_m"]
    u_r = p[:, :2] - hinge
    u_r /= np.linalg.norm(u_r, axis=1, keepdims=True)
    u_t = np.c_[-u_r[:, 1], u_r[:, 0]]
    e, F, U = t["e_pos_m"][:, :2], g["O_W_contact"][:, :2], t["O_F_task_N"][:, :2]
    K = t["K_trans_N_m"].reshape(-1, 3, 3)
    dot = lambda a, b: np.sum(a * b, axis=1)
    # F: the handle's force on the hand (the plant's contact); U: the control input, the task wrench the impedance
    # commands (paper 1's "interaction forces (control input)", which the Panda's external force observer reports)
    w_xy = np.linalg.eigvalsh(K[:, :2, :2])
    D = t["D_trans_Ns_m"].reshape(-1, 3, 3)
    d = {"t": t["plant_step"] * 1e-3, "state": t["state"], "e_c": dot(e, u_r), "e_f": dot(e, u_t), "F_c": dot(F, u_r),
         "F_f": dot(F, u_t), "U_c": dot(U, u_r), "U_f": dot(U, u_t), "k_ratio": w_xy[:, 1] / np.maximum(w_xy[:, 0], 1e-12),
         "tank": t["tank_energy_J"], "angle": g["door_angle_rad"], "x": p[:, 0], "y": p[:, 1],
         "kxx": K[:, 0, 0], "kxy": K[:, 0, 1], "kyy": K[:, 1, 1], "K": t["K_trans_N_m"], "k_c": np.einsum("ni,nij,nj->n", u_r, K[:, :2, :2], u_r),
         "k_f": np.einsum("ni,nij,nj->n", u_t, K[:, :2, :2], u_t), "d_f": np.einsum("ni,nij,nj->n", u_t, D[:, :2, :2], u_t),
         "v_f": dot(g["O_v_TCP"][:, :2], u_t), "k_fc": np.einsum("ni,nij,nj->n", u_t, K[:, :2, :2], u_r),
         "tank_cut": (t["status_bits"] & TANK_DEPLETED) != 0, "frozen": t["gmr_frozen"] != 0,
         # how far the plan lies off the real door's arc (through the grasp point): the handle holds the hand on it
         "plan_off_arc": np.linalg.norm(t["O_p_EE_d_m"][:, :2] - hinge, axis=1) - np.linalg.norm(p[0, :2] - hinge)}
    return d, len(tm["seq"]), len(gt["step"])


def metrics(d, plan):
    """Paper 1's metrics of one run (series from analyse): error and force along the panel and the arc over the
    opening, its first half and last 20 %, the tank, and the intervention's window."""
    opening = d["state"] == 2
    idx = np.flatnonzero(opening)
    first = idx[: len(idx) // 2]   # up to the middle of the opening
    second = idx[len(idx) // 2:]
    last = idx[int(0.8 * len(idx)):]
    def rms(v): return float(np.sqrt(np.mean(v[opening] ** 2)))
    def peak(v): return float(np.max(np.abs(v[opening])))
    # the controller's own still test (TCP slower than door.still_speed_m_s): the GMR input held
    torque, t0, t1 = plan["intervention"]
    w = (d["t"] >= t0) & (d["t"] < t1) & opening & d["frozen"]
    w[0] = False
    return {"F_constrained_end_N": float(np.mean(np.abs(d["F_c"][last]))),
            "e_constrained_end_mm": float(1e3 * np.mean(np.abs(d["e_c"][last]))),
            "k_c_end_N_m": float(np.mean(d["k_c"][last])),
            "paused_s": float(np.sum(np.hypot(d["e_c"], d["e_f"]) > plan["max_error_m"]) * 1e-3),
            "still_in_window_s": float(np.sum(w) * 1e-3),
            # while held, K must not move from one step to the next
            "K_change_in_window_N_m": float(np.max(np.abs(np.diff(d["K"], axis=0)[w[1:]]))) if np.any(w) else float("nan"),
            "K_max_N_m": float(np.max(np.abs(d["kxx"]))),
            "e_constrained_rms_mm": 1e3 * rms(d["e_c"]), "e_constrained_peak_mm": 1e3 * peak(d["e_c"]),
            "e_free_rms_mm": 1e3 * rms(d["e_f"]), "e_free_peak_mm": 1e3 * peak(d["e_f"]),
            "F_constrained_rms_N": rms(d["F_c"]), "F_constrained_peak_N": peak(d["F_c"]),
            "F_free_rms_N": rms(d["F_f"]), "F_free_peak_N": peak(d["F_f"]),
            "U_constrained_rms_N": rms(d["U_c"]), "U_constrained_peak_N": peak(d["U_c"]),
            "U_free_rms_N": rms(d["U_f"]), "U_free_peak_N": peak(d["U_f"]),
            "U_constrained_end_N": float(np.mean(np.abs(d["U_c"][last]))),
            "U_free_mean_N": float(np.mean(np.abs(d["U_f"][opening]))),
            "U_constrained_first_half_rms_N": float(np.sqrt(np.mean(d["U_c"][first] ** 2))),
            "U_constrained_peak_pct": float(100 * np.argmax(np.abs(d["U_c"][opening])) / max(np.sum(opening) - 1, 1)),
            "k_c_at_U_peak_N_m": float(d["k_c"][opening][np.argmax(np.abs(d["U_c"][opening]))]),
            # the applied stiffness's x-y axis ratio along the opening (paper 1, Fig. 4a's ellipses)
            "k_xy_ratio_min": float(np.min(d["k_ratio"][opening])), "k_xy_ratio_max": float(np.max(d["k_ratio"][opening])),
            "k_xy_ratio_mean": float(np.mean(d["k_ratio"][opening])),
            # the start of the opening (its first 0.2 s) and the two halves' courses, every 0.1 s (paper 1, Fig. 5)
            **initial_and_halves(d, idx, first, second),
            "final_angle_rad": float(d["angle"][-1]), "target_rad": plan["target_rad"],
            "opened_angle_rad": float(d["angle"][np.flatnonzero(opening)[-1]]),
            "tank_min_J": float(np.min(d["tank"])), "tank_cut_steps": int(np.sum(d["tank_cut"])), "done": bool(d["state"][-1] == DONE),
            "F_free_mean_N": float(np.mean(np.abs(d["F_f"][opening]))), "k_f_mean_N_m": float(np.mean(d["k_f"][opening])),
            # eq. 25's damping resists the motion along the arc: the stiffness holds D v, a lag of D v / k
            "lag_free_rms_mm": 1e3 * rms(d["d_f"] * d["v_f"] / np.maximum(d["k_f"], 1e-9)),
            # and the stiffness's coupling of the panel's error into the arc: 0 ~ U_f = -k_f e_f - k_fc e_c - d_f v_f
            "coupled_free_rms_mm": 1e3 * rms(d["k_fc"] * d["e_c"] / np.maximum(d["k_f"], 1e-9)),
            "predicted_free_rms_mm": 1e3 * rms(-(d["k_fc"] * d["e_c"] + d["d_f"] * d["v_f"]) / np.maximum(d["k_f"], 1e-9)),
            "d_f_mean_Ns_m": float(np.mean(d["d_f"][opening])), "v_f_rms_m_s": rms(d["v_f"]),
            "k_c_peak_N_m": float(np.max(d["k_c"][opening])),
            "e_constrained_first_half_rms_mm": 1e3 * float(np.sqrt(np.mean(d["e_c"][first] ** 2))),
            "F_constrained_first_half_rms_N": float(np.sqrt(np.mean(d["F_c"][first] ** 2))),
            "k_c_first_half_N_m": float(np.mean(d["k_c"][first])),
            "plan_off_arc_first_half_rms_mm": 1e3 * float(np.sqrt(np.mean(d["plan_off_arc"][first] ** 2))),
            # where along the opening the constrained force peaks, and the stiffness along the panel there
            "F_constrained_peak_pct": float(100 * np.argmax(np.abs(d["F_c"][opening])) / max(np.sum(opening) - 1, 1)),
            "k_c_at_F_peak_N_m": float(d["k_c"][opening][np.argmax(np.abs(d["F_c"][opening]))])}


def initial_and_halves(d, idx, first, second):
    """Paper 1's Fig. 5 read as numbers: the errors and control inputs at the start of the opening (mean |.| over its
    first 0.2 s), and |e| along the panel and the stiffness there every 0.1 s over each half (for their trends)."""
    start = idx[:200]
    out = {f"{k}_initial": float(np.mean(np.abs(d[k][start]))) for k in ("e_c", "e_f", "U_c", "U_f")}
    for name, part in (("first", first), ("second", second)):
        pick = part[::100]
        out[f"{name}_half_t_s"] = d["t"][pick].tolist()
        out[f"{name}_half_e_c_mm"] = (1e3 * np.abs(d["e_c"][pick])).tolist()
        out[f"{name}_half_k_c_N_m"] = d["k_c"][pick].tolist()
    return out


def stiffness_against_geometry(case1, iv):
    """Paper 1, Fig. 5c: the intervention run's translational x-y stiffness against the door's angle, and against
    time, beside Case 1's: the RMS over the intervention's opening of |K - K_case1| / |K_case1| (Frobenius norms)."""
    def K(d, rows):
        return np.c_[d["kxx"][rows], d["kxy"][rows], d["kyy"][rows]]
    o1, oi = np.flatnonzero(case1["state"] == 2), np.flatnonzero(iv["state"] == 2)
    ang = case1["angle"][o1]
    order = np.argsort(ang)
    at_angle = np.column_stack([np.interp(iv["angle"][oi], ang[order], K(case1, o1)[order, j]) for j in range(3)])
    at_time = np.column_stack([np.interp(iv["t"][oi], case1["t"][o1], K(case1, o1)[:, j]) for j in range(3)])
    rel = lambda ref: float(np.sqrt(np.mean(np.sum((K(iv, oi) - ref) ** 2, axis=1) / np.sum(ref ** 2, axis=1))))
    return {"K_vs_angle_rel": rel(at_angle), "K_vs_time_rel": rel(at_time)}


# the report's table (and the README's): label, RMS key, peak key (over the opening phase)
TABLE_ROWS = [("tracking error, free: RMS / peak [mm]", "e_free_rms_mm", "e_free_peak_mm"),
              ("tracking error, constrained: RMS / peak [mm]", "e_constrained_rms_mm", "e_constrained_peak_mm"),
              ("control input, free: RMS / peak [N]", "U_free_rms_N", "U_free_peak_N"),
              ("control input, constrained: RMS / peak [N]", "U_constrained_rms_N", "U_constrained_peak_N"),
              ("handle's force on the hand, free: RMS / peak [N]", "F_free_rms_N", "F_free_peak_N"),
              ("handle's force on the hand, constrained: RMS / peak [N]", "F_constrained_rms_N", "F_constrained_peak_N")]


def constrained_spread(m):
    """How far the cases' constrained errors lie apart, against the smallest measurable difference (stats.FLOOR):
    with a rigid grasp they are the planner's offset whatever the stiffness; with the compliant one they are not."""
    out = []
    for key, what in (("e_constrained_rms_mm", "over the opening"), ("e_constrained_first_half_rms_mm", "over its first half")):
        v = [m[c][key] for c in ("case1", "case2", "case3")]
        spread = (max(v) - min(v)) / max(v)
        out.append(f"{what} {' / '.join(f'{x:.2f}' for x in v)} mm, {100 * spread:.1f} % apart ("
                   + ("more" if spread > stats.FLOOR else "less") + f" than the {100 * stats.FLOOR:.0f} % a difference must exceed)")
    return "Constrained error (RMS) of Cases 1 / 2 / 3: " + "; ".join(out) + "."


def stiffness_ratio_row(m):
    """The applied stiffness's x-y axis ratio along the opening, per case: mean (min..max)."""
    return ("| stiffness x-y axis ratio along the opening: mean (min..max) | " + " | ".join(
        f"{m[c]['k_xy_ratio_mean']:.2f} ({m[c]['k_xy_ratio_min']:.2f}..{m[c]['k_xy_ratio_max']:.2f})" for c in ("case1", "case2", "case3"))
        + " |")


def figures(plan, data, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colors = {"case1": "tab:green", "case2": "tab:orange", "case3": "tab:blue"}
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for name in ("case1", "case2", "case3"):
        d = data[name]
        for (i, j), key, label in (((0, 0), "e_f", "tracking error, free [mm]"), ((1, 0), "e_c", "tracking error, constrained [mm]"),
                                   ((0, 1), "U_f", "control input, free [N]"), ((1, 1), "U_c", "control input, constrained [N]")):
            ax[i, j].plot(d["t"], d[key] * (1e3 if key.startswith("e") else 1.0), color=colors[name], label=name.replace("case", "Case "))
            ax[i, j].set_ylabel(label)
    for a in ax[1]:
        a.set_xlabel("time [s]")
    ax[0, 0].legend()
    fig.suptitle("Paper 1, Fig. 5a-b: tracking error and interaction force (control input; hinge off its nominal place)")
    fig.tight_layout()
    fig.savefig(out / "fig5ab_error_force.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(1, 3, figsize=(13, 4.5), sharey=True)
    hinge = np.array(plan["nominal_hinge_m"]) + np.array(plan["hinge_offset_m"])
    for a, name in zip(ax, ("case1", "case2", "case3")):
        d = data[name]
        a.plot(d["x"], d["y"], "k-", lw=1)
        th = np.linspace(0, plan["target_rad"] * 1.05, 100)
        nominal = np.array(plan["nominal_hinge_m"])
        a.plot(nominal[0] - plan["radius_m"] * np.sin(th), nominal[1] - plan["radius_m"] * np.cos(th), "b:", lw=1,
               label="planned (nominal door)")
        # the real door: its handle starts at the start TCP (grasped there), turning about the real hinge
        r0 = np.array([d["x"][0], d["y"][0]]) - hinge
        phi0 = math.atan2(r0[1], r0[0])
        a.plot(hinge[0] + np.linalg.norm(r0) * np.cos(phi0 - th), hinge[1] + np.linalg.norm(r0) * np.sin(phi0 - th), "r:", lw=1,
               label="real door arc")
        idx = np.linspace(0, len(d["t"]) - 1, 8).astype(int)
        for i in idx:
            K = np.array([[d["kxx"][i], d["kxy"][i]], [d["kxy"][i], d["kyy"][i]]])
            w, V = np.linalg.eigh(K)
            s = 0.04 / max(w.max(), 1e-9)  # half-axes proportional to the eigenvalues, as Fig. 3 (plots.py) and paper 1
            ang = np.linspace(0, 2 * np.pi, 60)
            pts = V @ np.vstack([w[0] * s * np.cos(ang), w[1] * s * np.sin(ang)])
            a.plot(d["x"][i] + pts[0], d["y"][i] + pts[1], color="tab:green", lw=1)
        a.set_title(name.replace("case", "Case "))
        a.set_xlabel("x [m]")
        a.set_aspect("equal")
    ax[0].set_ylabel("y [m]")
    ax[0].legend(loc="lower left", fontsize=8)
    fig.suptitle("Paper 1, Fig. 4a: executed paths and translational stiffness ellipses (x-y; half-axes proportional to "
                 "the eigenvalues, the largest 4 cm)")
    fig.tight_layout()
    fig.savefig(out / "fig4a_paths_stiffness.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    for name in ("case1", "case2", "case3"):
        ax.plot(data[name]["t"], data[name]["tank"], color=colors[name], label=name.replace("case", "Case "))
    ax.axhline(plan["tank_T_low_J"], color="k", ls="--", lw=1, label="T_l")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tank energy [J]")
    ax.legend()
    ax.set_title("Paper 1, Fig. 4b: tank energy")
    fig.tight_layout()
    fig.savefig(out / "fig4b_tank.png", dpi=110)
    plt.close(fig)

    if "intervention" not in data:
        return ["fig5ab_error_force.png", "fig4a_paths_stiffness.png", "fig4b_tank.png"]
    d = data["intervention"]
    torque, t0, t1 = plan["intervention"]
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax[0].plot(d["t"], d["angle"], label="door angle [rad]")
    ax[1].plot(d["t"], 1e3 * np.hypot(d["e_c"], d["e_f"]), label="|tracking error| [mm]")
    ax[1].axhline(50, color="k", ls="--", lw=1, label="planner stops (50 mm)")
    ax[2].plot(d["t"], d["kxx"], label="K_xx")
    ax[2].plot(d["t"], d["kyy"], label="K_yy")
    ax[2].plot(d["t"], d["kxy"], label="K_xy")
    ax[3].plot(d["t"], d["tank"], label="tank [J]")
    for a in ax:
        a.axvspan(t0, t1, color="gold", alpha=0.3)
        a.legend(loc="upper left", fontsize=8)
    ax[2].set_ylabel("N/m")
    ax[3].set_xlabel("time [s]")
    fig.suptitle(f"Paper 1, Fig. 5c: {torque} N at the handle against the opening from {t0} to {t1} s (Case 1)")
    fig.tight_layout()
    fig.savefig(out / "fig5c_intervention.png", dpi=110)
    plt.close(fig)
    return ["fig5ab_error_force.png", "fig4a_paths_stiffness.png", "fig4b_tank.png", "fig5c_intervention.png"]


def door_claims(m, plan):
    """Paper 1's verdicts (experiments/paper1_claims.py) with the door report's reasons, as claims.json records."""
    return [v.record() for v in paper1_claims.judge(m, plan, door_reasons(m, plan))]


def door_reasons(m, plan):
    """Why a claim may not hold, from the runs' diagnostics: {claim id: text} (printed only where it does not)."""
    c1, c2, c3 = m["case1"], m["case2"], m["case3"]
    three = lambda key, f="{:.2f}": " / ".join(f.format(x[key]) for x in (c1, c2, c3))
    lag = ("the damping term resists the motion along the arc (eq. 25 has v_d = 0), so the stiffness holds D v there: the "
           f"damping along the arc {three('d_f_mean_Ns_m', '{:.1f}')} Ns/m at {three('v_f_rms_m_s', '{:.3f}')} m/s RMS over "
           f"the stiffness {three('k_f_mean_N_m', '{:.0f}')} N/m gives a lag of {three('lag_free_rms_mm')} mm RMS, and the "
           f"stiffness's x-y coupling carries the panel's error into the arc by {three('coupled_free_rms_mm')} mm RMS: together "
           f"(-(k_fc e_c + d_f v_f) / k_f, each step) {three('predicted_free_rms_mm')} mm RMS"
           if plan.get("law", "eq25") == "eq25" else
           f"the stiffness along the arc averages {three('k_f_mean_N_m', '{:.0f}')} N/m over the opening and the control input "
           f"along it {three('U_free_rms_N')} N RMS")
    friction_N = plan["door_friction_Nm"] / plan["radius_m"]
    grasp = (f"the {plan.get('grasp', 'rigid')} grasp" + (f" ({plan['grasp_stiffness_N_m']:.0f} N/m)" if plan.get("grasp") == "compliant" else ""))
    peak = (f"the control input along the panel peaks {three('U_constrained_peak_pct', '{:.0f}')} % of the way through the opening, "
            f"where the stiffness along the panel is {three('k_c_at_U_peak_N_m', '{:.0f}')} N/m (its peak over the opening "
            f"{three('k_c_peak_N_m', '{:.0f}')} N/m)")
    out = {"p1.fig5.free_error_lowest": lag,
           "p1.fig5.free_input_lowest": f"along the arc the control input turns the door against the hinge friction "
                                        f"({friction_N:.2f} N at the handle) and the door's inertia: its mean is "
                                        f"{three('U_free_mean_N')} N, the handle's force on the hand {three('F_free_rms_N')} N RMS",
           "p1.fig5.constrained_first_half_less": f"the planned path lies {three('plan_off_arc_first_half_rms_mm')} mm (RMS) off "
                                                  f"the real door's arc; {grasp} and the stiffness along the panel "
                                                  f"({three('k_c_first_half_N_m', '{:.0f}')} N/m over the first half) share that offset",
           "p1.fig5.constrained_first_half_input_much_larger": peak,
           "p1.fig5.constrained_end_case3_larger": f"over the last 20 % of the opening the stiffness along the panel is "
                                                   f"{three('k_c_end_N_m', '{:.0f}')} N/m and the constrained error "
                                                   f"{three('e_constrained_end_mm', '{:.1f}')} mm; the CDS's x-y axis ratio along "
                                                   f"the path is {plan['cds_xy_ratio_span'][0]:.2f}..{plan['cds_xy_ratio_span'][1]:.2f}",
           "p1.fig4b.full_stiffness_realised": f"the energy the varying stiffness took exceeded what the tank held above T_l in "
                                               f"{sum(x['tank_cut_steps'] for x in (c1, c2, c3))} steps",
           "p1.fig4a.case2_more_elongated": f"the applied stiffness's x-y axis ratio along the opening: {three('k_xy_ratio_mean')} "
                                            f"(Case 2's is the CDS's own, scaled; Case 1's the LQR's of it)"}
    out["p1.fig4a.case3_more_isotropic"] = out["p1.fig4a.case2_more_elongated"]
    out["p1.fig5.constrained_initial"] = (f"the hand starts at the handle, so each case starts with no error along the panel "
                                          f"({three('e_c_initial', '{:.2e}')} m over the opening's first 0.2 s) and no force "
                                          f"there ({three('U_c_initial', '{:.3f}')} N): paper 1 had an initial position mismatch")
    out["p1.fig5.constrained_first_half_decreasing"] = (f"the planned circle about the nominal hinge drifts off the real door's "
                                                        f"arc as the door opens ({three('plan_off_arc_first_half_rms_mm')} mm RMS "
                                                        f"over the first half), so the error along the panel grows from 0")
    out["p1.fig5.constrained_second_half_case3_flat"] = out["p1.fig5.constrained_first_half_decreasing"].replace("first half", "opening")
    if "intervention" in m:
        iv = m["intervention"]
        out["p1.fig5c.waits_then_completes"] = (f"the error never exceeded {1e3 * plan['max_error_m']:.0f} mm (peak "
                                                f"{max(iv['e_free_peak_mm'], iv['e_constrained_peak_mm']):.1f} mm)" if iv["paused_s"] <= 0
                                                else f"the door ended {math.degrees(plan['target_rad'] - iv['opened_angle_rad']):.1f} "
                                                     f"deg short, done {iv['done']}")
    return out


def cmd_report(a):
    out = pathlib.Path(a.out)
    plan_path = out / "plan.json"
    if not plan_path.exists():
        fail(f"{plan_path}: no runs yet (door_experiment run)")
    plan = json.loads(plan_path.read_text())
    data, m, counts = {}, {}, {}
    for name, run in plan["runs"].items():
        if "valid" not in run:
            run.update(validity(plan, name))
        if "run_error" in run:
            fail(f"{name}: {run['invalid_reason']} (no logs to report)")
        data[name], n_tm, n_gt = analyse(plan, name)
        m[name] = {**metrics(data[name], plan), "valid": run["valid"], "invalid_reason": run["invalid_reason"]}
        counts[name] = (n_tm, n_gt)
    if "intervention" in data and "case1" in data:
        m["intervention"].update(stiffness_against_geometry(data["case1"], data["intervention"]))
    figs = figures(plan, data, out)
    lines = ["# Door opening, paper 1 (Section III), reproduced in simulation", "",
             f"Door: radius {plan['radius_m']} m, nominal hinge {np.round(plan['nominal_hinge_m'], 4).tolist()} m, "
             f"real hinge off it by {plan['hinge_offset_m']} m; target {math.degrees(plan['target_rad']):.0f} deg. "
             f"Case 2 scale {plan['case2_scale']:.1f} (mean x-y stiffness-ellipse area equal to Case 1's along the path); "
             f"Case 3: Case 1's CDS at the start. Planner: {'the nominal circle (paper 1)' if plan.get('hinge_planner', 'nominal') == 'nominal' else 'the circle about the hinge fitted to the hand path'}. GMR input: the measured TCP position. The tank's constant stiffness K_c "
             f"is each case's average along the planned path (x-y diagonal "
             + ", ".join(f"Case {c} {K[0][0]:.0f}/{K[1][1]:.0f} N/m" for c, K in plan["K_c_N_m"].items()) + "). "
             + (f"Demonstrator: a standing adult of {plan['demonstrator']['height_m']} m, shoulder "
                f"{plan['demonstrator']['front_m']} m in front of the closed door and {plan['demonstrator']['lateral_m']} m "
                f"beside its handle, elbow swivel {plan['demonstrator']['swivel_deg']:.0f} deg (the default stance, chosen "
                f"before any claim was looked at; make stance-study varies it); the CDS's x-y axis ratio along the path "
                f"{plan['cds_xy_ratio_span'][0]:.2f}..{plan['cds_xy_ratio_span'][1]:.2f}, its major axis "
                f"{min(plan['cds_major_to_panel_deg']):.0f}..{max(plan['cds_major_to_panel_deg']):.0f} deg from the panel. "
                if plan.get("demonstrator") else "")
             + f"Law: {'eq. 25 (v_d = 0: F = -D J dq + K e, as paper 1 ran it)' if plan.get('law', 'eq25') == 'eq25' else 'eq. 24 (the planner v_d and the feedforward Lambda a_d + mu v_d)'}; "
             f"opening planned over {plan.get('open_s', OPEN_S):g} s (paper 1: 10 s); grasp: {plan.get('grasp', 'rigid')}"
             + (f" ({plan['grasp_stiffness_N_m']:.0f} N/m, {plan['grasp_damping_Ns_m']:.0f} Ns/m: the soft hand)" if plan.get("grasp") == "compliant" else "")
             + ". Constrained = along the panel (towards the real hinge), free = along the arc, during the opening phase: "
             "errors p - p_d; the control input, the task wrench the impedance commands (paper 1's \"interaction forces "
             "(control input)\", measured there by the Panda's external force observer; the claims on force use it), and "
             "beside it the handle's force on the hand.", "",
             "| | Case 1 (GMR + LQR) | Case 2 (GMR + scaled CDS) | Case 3 (constant CDS + LQR) |", "|---|---|---|---|"]
    rows = TABLE_ROWS
    for label, a_key, b_key in rows:
        lines.append(f"| {label} | " + " | ".join(f"{m[c][a_key]:.2f} / {m[c][b_key]:.2f}" for c in ("case1", "case2", "case3")) + " |")
    lines.append(stiffness_ratio_row(m))
    lines.append("| door angle at the end of the opening [rad] | " + " | ".join(f"{m[c]['opened_angle_rad']:.3f}" for c in ("case1", "case2", "case3")) + " |")
    lines.append(f"| lowest tank energy [J] (T_l = {plan['tank_T_low_J']}) | " + " | ".join(f"{m[c]['tank_min_J']:.3f}" for c in ("case1", "case2", "case3")) + " |")
    lines.append("| steps the tank cut the varying stiffness | " + " | ".join(str(m[c]["tank_cut_steps"]) for c in ("case1", "case2", "case3")) + " |")
    lines += ["", constrained_spread(m)]
    bad = [n for n in plan["runs"] if not m[n]["valid"]]
    if bad:
        lines += ["", "## Invalid runs (their claims are not measured)", ""] + [f"- {n}: {m[n]['invalid_reason']}" for n in bad]
    lines += ["", "## Paper 1's claims against our data", ""]
    verdicts = door_claims(m, plan)
    lines += [registry.render(c) for c in verdicts]
    if "intervention" in m:
        iv = m["intervention"]
        torque, t0, t1 = plan["intervention"]
        lines += ["", f"## External intervention (Fig. 5c): {torque} N at the handle against the opening from {t0} s to {t1} s, "
                  "Case 1", "",
                  f"Door angle at the end of the opening {iv['opened_angle_rad']:.3f} rad (target {plan['target_rad']:.3f}); peak tracking error "
                  f"{max(iv['e_free_peak_mm'], iv['e_constrained_peak_mm']):.1f} mm; the planner waited (error above "
                  f"{1e3 * plan['max_error_m']:.0f} mm) for {iv['paused_s']:.2f} s; the GMR input was held for "
                  f"{iv['still_in_window_s']:.2f} s of the window (largest step-to-step change of K there "
                  f"{stats.num(iv['K_change_in_window_N_m'], '.3g')} N/m); lowest tank {iv['tank_min_J']:.3f} J; "
                  + ("valid" if iv["valid"] else f"INVALID: {iv['invalid_reason']}") + "."]
    lines += ["", "Figures: " + ", ".join(figs) + ". Logs: "
              + ", ".join(f"{n}.telemetry.lcmlog ({counts[n][0]} messages), {n}.ground_truth.lcmlog ({counts[n][1]})" for n in plan["runs"]), ""]
    (out / "report.md").write_text("\n".join(lines))
    strict_json.write(out / "metrics.json", m)
    strict_json.write(out / "claims.json", verdicts)
    table = [f"{'':34s} {'Case 1':>16s} {'Case 2':>16s} {'Case 3':>16s}"]
    for label, a_key, b_key in rows:
        table.append(f"{label.split(':')[0] + ' RMS/peak':34s} " + " ".join(f"{m[c][a_key]:7.2f} /{m[c][b_key]:7.2f}" for c in ("case1", "case2", "case3")))
    table.append(f"{'opened angle [rad]':34s} " + " ".join(f"{m[c]['opened_angle_rad']:16.3f}" for c in ("case1", "case2", "case3")))
    table.append(f"{'lowest tank [J]':34s} " + " ".join(f"{m[c]['tank_min_J']:16.3f}" for c in ("case1", "case2", "case3")))
    print("\n".join(table))
    print(f"door_experiment: report in {out / 'report.md'}, figures in {out}/")
    return invalid_exit(plan, a.allow_invalid)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run the four door runs (inside an isolated network) and log them")
    r.add_argument("--scene", default=str(locations.data("scenes") / "door.toml"), help="door scene (default: %(default)s)")
    r.add_argument("--out", default="out/door", help="output folder (default: %(default)s)")
    r.add_argument("--can", default="socketcan:vcan0", help="CAN link URI (default: %(default)s)")
    r.add_argument("--model", help="GMR model file (default: train one for the nominal door)")
    r.add_argument("--no-rrd", dest="rrd", action="store_false",
                   help="no rerun recording per run (default: OUT/RUN.rrd beside the logs, about 1 s and 8 MB each)")
    demonstrations.add_person_arguments(r)
    r.add_argument("--runs", default=",".join(RUNS), help="runs to make, of %(default)s (default: all)")
    r.add_argument("--hinge", choices=("nominal", "estimate"), default="nominal",
                   help="the planner's circle: nominal (paper 1: the mismatch with the real door is what the cases' "
                        "impedances absorb) or estimate (fitted to the hand's path: opens any door of the envelope to its "
                        "target) (default: %(default)s)")
    r.add_argument("--opening-deg", type=float, default=60.0, help="target opening [deg] (default: %(default)s)")
    r.add_argument("--open-s", type=float, default=OPEN_S, help="planned opening time [s] (paper 1: %(default)s)")
    r.add_argument("--law", choices=("eq25", "eq24"), default="eq25",
                   help="the impedance law: eq25 (paper 1's, v_d = 0) or eq24 (with the planner's v_d and the feedforward "
                        "Lambda a_d + mu v_d) (default: %(default)s)")
    r.add_argument("--r", type=float, default=1e-6, help="LQR control weight (paper 1: %(default)s)")
    r.add_argument("--duration-s", type=float, help="simulated time per run [s] (default: the opening + 6 s)")
    r.add_argument("--intervention", type=float, nargs=3, metavar=("N", "FROM_S", "TO_S"),
                   help="the intervention run's force at the handle against the opening [N] and its window [s] "
                        f"(default: {INTERVENTION_N:g} N from {100 * INTERVENTION_AT:.0f} %% of the opening for "
                        f"{INTERVENTION_S:g} s: {' '.join(map(str, default_intervention(OPEN_S)))} with --open-s {OPEN_S:g})")
    p = sub.add_parser("report", help="figures and report.md from the logs")
    p.add_argument("--out", default="out/door", help="folder of the runs (default: %(default)s)")
    for x in (r, p):
        x.add_argument("--allow-invalid", action="store_true", help="exit 0 even when runs are invalid (they are still listed)")
    a = ap.parse_args(argv)
    if a.cmd == "run":
        if not 5.0 <= a.opening_deg <= 130.0:
            r.error(f"--opening-deg must be in [5, 130], got {a.opening_deg}")
        if not 0.5 <= a.open_s <= 120.0:
            r.error(f"--open-s must be in [0.5, 120] s, got {a.open_s}")
        a.intervention = tuple(a.intervention) if a.intervention else default_intervention(a.open_s)
        a.duration_s = a.duration_s if a.duration_s else a.open_s + 6.0
        if demonstrations.person_arguments_error(a):
            r.error(demonstrations.person_arguments_error(a))
        a.runs = a.runs.split(",")
        if not set(a.runs) <= set(RUNS) or not {"case1", "case2", "case3"} <= set(a.runs):
            r.error(f"--runs: case1, case2 and case3 and optionally intervention, got {','.join(a.runs)}")
        return cmd_run(a)
    return cmd_report(a)


if __name__ == "__main__":
    sys.exit(main())
