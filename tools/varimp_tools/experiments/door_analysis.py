"""Paper 1's door runs, measured from their logs: a run's validity, its per-step series in the real door's constrained
(along the panel, towards the real hinge) and free (along the arc) directions, and its metrics (pure functions of
those series)."""

import math

import numpy as np

from varimp_tools import panda, protocol, run_validity
from varimp_tools.run_log import LogError, read_run, select_rows

TANK_DEPLETED = protocol.values(run_validity.DB, "CtrlStatus", "Status")["TANK_DEPLETED"]
PHASES = protocol.door_phases(run_validity.DB)
DONE, OPEN = PHASES["DONE"], PHASES["OPEN"]


def opened_angle(tm, gt, at):
    """The real door's angle at the end of the opening phase (before the hand lets go) [rad]."""
    rows = np.flatnonzero((tm["state"] == OPEN) & (at >= 0))
    return float(gt["door_angle_rad"][at[rows[-1]]]) if len(rows) else float(gt["door_angle_rad"][-1])


def validity(plan, run):
    """The run's validity (varimp_tools.run_validity): the task is the door opened, the controller's door
    state machine done and the door within 5 deg of the target. run: a DoorRun (or what has its fields)."""
    if run.run_error:
        return {"valid": False, "invalid_reason": run.run_error}
    try:
        tm, gt, at = read_run(run.log)
    except LogError as e:
        return {"valid": False, "invalid_reason": str(e)}
    angle, target = opened_angle(tm, gt, at), plan["target_rad"]
    done = int(tm["state"][-1]) == DONE and abs(angle - target) <= math.radians(5.0)
    r = run_validity.check(
        tm,
        gt,
        at,
        run.ctrl or {},
        run.plant or {},
        (
            done,
            f"door task state {int(tm['state'][-1])} at the end ({DONE} = done), door opened to "
            f"{math.degrees(angle):.1f} deg of {math.degrees(target):.1f} (within 5 required)",
        ),
    )
    r.pop("wrench_refused_steps")
    return r


def analyse(plan, log):
    """Per-step series of one run (telemetry rows answered by a ground-truth step) and its message counts. F: the
    handle's force on the hand (the plant's contact); U: the control input, the task wrench the impedance commands
    (paper 1's "interaction forces (control input)", which the Panda's external force observer reports). LogError
    when the logs cannot be read."""
    tm, gt, at = read_run(log)
    hinge = np.array(plan["nominal_hinge_m"]) + np.array(plan["hinge_offset_m"])  # the real hinge
    ok = at >= 0
    g, t = select_rows(gt, at[ok]), select_rows(tm, ok)  # the answered steps of ground truth and telemetry
    p = t["O_p_EE_m"]
    u_r = p[:, :2] - hinge
    u_r /= np.linalg.norm(u_r, axis=1, keepdims=True)
    u_t = np.c_[-u_r[:, 1], u_r[:, 0]]
    e, F, U = t["e_pos_m"][:, :2], g["O_W_contact"][:, :2], t["O_F_task_N"][:, :2]
    K = t["K_trans_N_m"].reshape(-1, 3, 3)
    D = t["D_trans_Ns_m"].reshape(-1, 3, 3)
    dot = lambda a, b: np.sum(a * b, axis=1)
    along = lambda a, M, b: np.einsum("ni,nij,nj->n", a, M[:, :2, :2], b)
    w_xy = np.linalg.eigvalsh(K[:, :2, :2])
    d = {
        "t": t["plant_step"] * panda.CONTROL_PERIOD_S,
        "state": t["state"],
        "e_c": dot(e, u_r),
        "e_f": dot(e, u_t),
        "F_c": dot(F, u_r),
        "F_f": dot(F, u_t),
        "U_c": dot(U, u_r),
        "U_f": dot(U, u_t),
        "k_ratio": w_xy[:, 1] / np.maximum(w_xy[:, 0], 1e-12),
        "tank": t["tank_energy_J"],
        "angle": g["door_angle_rad"],
        "x": p[:, 0],
        "y": p[:, 1],
        "kxx": K[:, 0, 0],
        "kxy": K[:, 0, 1],
        "kyy": K[:, 1, 1],
        "K": t["K_trans_N_m"],
        "k_c": along(u_r, K, u_r),
        "k_f": along(u_t, K, u_t),
        "d_f": along(u_t, D, u_t),
        "v_f": dot(g["O_v_TCP"][:, :2], u_t),
        "k_fc": along(u_t, K, u_r),
        "tank_cut": (t["status_bits"] & TANK_DEPLETED) != 0,
        "frozen": t["gmr_frozen"] != 0,
        # how far the plan lies off the real door's arc (through the grasp point): the handle holds the hand on it
        "plan_off_arc": np.linalg.norm(t["O_p_EE_d_m"][:, :2] - hinge, axis=1) - np.linalg.norm(p[0, :2] - hinge),
    }
    return d, len(tm["seq"]), len(gt["step"])


def metrics(d, plan):
    """Paper 1's metrics of one run (series from analyse): error, control input and force along the panel and the arc
    over the opening, its first half and last 20 %, the tank, and the intervention's window."""
    opening = d["state"] == OPEN
    idx = np.flatnonzero(opening)
    first, second, last = idx[: len(idx) // 2], idx[len(idx) // 2 :], idx[int(0.8 * len(idx)) :]
    rms = lambda v, rows=opening: float(np.sqrt(np.mean(v[rows] ** 2)))
    peak = lambda v: float(np.max(np.abs(v[opening])))
    at_peak = lambda v: int(np.argmax(np.abs(v[opening])))
    end = lambda v: float(np.mean(np.abs(v[last])))
    k_f = np.maximum(d["k_f"], 1e-9)
    m = {
        "e_constrained_end_mm": 1e3 * end(d["e_c"]),
        "F_constrained_end_N": end(d["F_c"]),
        "U_constrained_end_N": end(d["U_c"]),
        "k_c_end_N_m": float(np.mean(d["k_c"][last])),
        "K_max_N_m": float(np.max(np.abs(d["kxx"]))),
        "paused_s": float(np.sum(np.hypot(d["e_c"], d["e_f"]) > plan["max_error_m"]) * panda.CONTROL_PERIOD_S),
    }
    for name, key, scale in (
        ("e_constrained", "e_c", 1e3),
        ("e_free", "e_f", 1e3),
        ("F_constrained", "F_c", 1.0),
        ("F_free", "F_f", 1.0),
        ("U_constrained", "U_c", 1.0),
        ("U_free", "U_f", 1.0),
    ):
        unit = "mm" if scale > 1 else "N"
        m[f"{name}_rms_{unit}"], m[f"{name}_peak_{unit}"] = scale * rms(d[key]), scale * peak(d[key])
    m.update(
        {
            "U_free_mean_N": float(np.mean(np.abs(d["U_f"][opening]))),
            "F_free_mean_N": float(np.mean(np.abs(d["F_f"][opening]))),
            "U_constrained_first_half_rms_N": rms(d["U_c"], first),
            "F_constrained_first_half_rms_N": rms(d["F_c"], first),
            "e_constrained_first_half_rms_mm": 1e3 * rms(d["e_c"], first),
            # where along the opening the constrained input and force peak, and the stiffness along the panel there
            "U_constrained_peak_pct": float(100 * at_peak(d["U_c"]) / max(np.sum(opening) - 1, 1)),
            "k_c_at_U_peak_N_m": float(d["k_c"][opening][at_peak(d["U_c"])]),
            "F_constrained_peak_pct": float(100 * at_peak(d["F_c"]) / max(np.sum(opening) - 1, 1)),
            "k_c_at_F_peak_N_m": float(d["k_c"][opening][at_peak(d["F_c"])]),
            # the applied stiffness's x-y axis ratio along the opening (paper 1, Fig. 4a's ellipses)
            "k_xy_ratio_min": float(np.min(d["k_ratio"][opening])),
            "k_xy_ratio_max": float(np.max(d["k_ratio"][opening])),
            "k_xy_ratio_mean": float(np.mean(d["k_ratio"][opening])),
            "final_angle_rad": float(d["angle"][-1]),
            "target_rad": plan["target_rad"],
            "opened_angle_rad": float(d["angle"][idx[-1]]),
            "tank_min_J": float(np.min(d["tank"])),
            "tank_cut_steps": int(np.sum(d["tank_cut"])),
            "done": bool(d["state"][-1] == DONE),
            "k_f_mean_N_m": float(np.mean(d["k_f"][opening])),
            "d_f_mean_Ns_m": float(np.mean(d["d_f"][opening])),
            "v_f_rms_m_s": rms(d["v_f"]),
            "k_c_peak_N_m": float(np.max(d["k_c"][opening])),
            "k_c_first_half_N_m": float(np.mean(d["k_c"][first])),
            "plan_off_arc_first_half_rms_mm": 1e3 * rms(d["plan_off_arc"], first),
            # eq. 25's damping resists the motion along the arc: the stiffness holds D v, a lag of D v / k
            "lag_free_rms_mm": 1e3 * rms(d["d_f"] * d["v_f"] / k_f),
            # and the stiffness's coupling of the panel's error into the arc: 0 ~ U_f = -k_f e_f - k_fc e_c - d_f v_f
            "coupled_free_rms_mm": 1e3 * rms(d["k_fc"] * d["e_c"] / k_f),
            "predicted_free_rms_mm": 1e3 * rms(-(d["k_fc"] * d["e_c"] + d["d_f"] * d["v_f"]) / k_f),
        }
    )
    m.update(held_still(d, plan, opening))
    m.update(initial_and_halves(d, idx, first, second))
    return m


def held_still(d, plan, opening):
    """The intervention's window: how long the controller's own still test (TCP slower than door.still_speed_m_s) held
    the GMR input, and K's largest step-to-step change while held (it must not move)."""
    _, t0, t1 = plan["intervention"]
    w = (d["t"] >= t0) & (d["t"] < t1) & opening & d["frozen"]
    w[0] = False
    return {
        "still_in_window_s": float(np.sum(w) * panda.CONTROL_PERIOD_S),
        "K_change_in_window_N_m": float(np.max(np.abs(np.diff(d["K"], axis=0)[w[1:]]))) if np.any(w) else float("nan"),
    }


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

    o1, oi = np.flatnonzero(case1["state"] == OPEN), np.flatnonzero(iv["state"] == OPEN)
    ang = case1["angle"][o1]
    order = np.argsort(ang)
    at_angle = np.column_stack([np.interp(iv["angle"][oi], ang[order], K(case1, o1)[order, j]) for j in range(3)])
    at_time = np.column_stack([np.interp(iv["t"][oi], case1["t"][o1], K(case1, o1)[:, j]) for j in range(3)])
    rel = lambda ref: float(np.sqrt(np.mean(np.sum((K(iv, oi) - ref) ** 2, axis=1) / np.sum(ref**2, axis=1))))
    return {"K_vs_angle_rel": rel(at_angle), "K_vs_time_rel": rel(at_time)}


def measure(plan):
    """Every run's series, metrics (with its validity) and message counts; the intervention's stiffness against the
    door's angle. plan["runs"]: DoorRuns, checked. LogError when a run's logs cannot be read."""
    data, m, counts = {}, {}, {}
    for name, run in plan["runs"].items():
        data[name], n_tm, n_gt = analyse(plan, run.log)
        m[name] = {**metrics(data[name], plan), "valid": run.valid, "invalid_reason": run.invalid_reason}
        counts[name] = (n_tm, n_gt)
    if "intervention" in data and "case1" in data:
        m["intervention"].update(stiffness_against_geometry(data["case1"], data["intervention"]))
    return data, m, counts
