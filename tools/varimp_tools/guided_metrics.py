"""Paper 2's metrics (Section V, eqs. 25, 27, 29-31), exactly as the paper defines them, on the per-step
arrays of one run. Pure functions of numpy arrays: the experiment runner reads the logs into them and the
tests feed them hand-made logs.

Task window: paper 2 integrates E (eq. 29) over "the non-repetitive task duration or the duration of the
last iteration for the repetitive task", J over the task duration T_0 (eq. 25) or the last iteration's
T_m (eq. 27). Here a pass's duration is its target's movement, from its first to its last moving step:
non-repetitive tasks use the one pass, repetitive tasks the last one. The pause after a pass (the hand
holds still) is no part of the task.
Plane: paper 2's n = 2. Its tasks are planar paths, so e, f_h and v are taken in the task's plane
(x and y of the task coordinates, which are the base frame's axes shifted to the task origin); carving and
grinding press ~2 mm below the surface at every step, which is no path error. The 3-D values over the same
window are reported beside, labelled.
Which e: eq. 29 integrates ||e||, and eq. 13 defines e = x - x_r, the robot's error against the reference x_r that
eq. 5 makes of the human's force. Only the learning laws track x_r; under control off and the velocity-based law
nothing does, and x_r drifts with the force the human holds against the field, so an E of eq. 13 there measures
the admittance model, not the task. The H-MAN's subjects tracked "the target displayed on the GUI", so the field
experiments' E is against that moving target, e_h = x - x_h (E); the carving and grinding subjects traced "a
reference shape previously traced by the robot", and paper 2 speaks of a "path error" there, so theirs is the
distance to that shape, the nearest point of the path the target traces (E_path; time lag along the path is no
path error). E of eq. 13 (E_r) is reported beside, in every experiment.
P_E, P_F (eqs. 30-31): a ratio of means, (mean E_N - mean E) / mean E_N. The paper compares the conditions'
values over trials that were run in a pseudo-random order, not pairwise; a ratio of means also stays
defined when one trial's E_N is small. The mean and spread of the per-trial paired ratios (our trials are
paired: same subject, same seed) are reported beside."""

import numpy as np

from varimp_tools import panda

PLANE = (0, 1)  # paper 2's n = 2: x, y of the task coordinates


def pass_window(passes, moving, k):
    """Steps of pass k's movement: from its target's first to its last moving step (bool mask)."""
    idx = np.flatnonzero((passes == k) & moving)
    mask = np.zeros(len(passes), bool)
    if len(idx):
        mask[idx[0] : idx[-1] + 1] = True
    return mask


def task_window(passes, moving, repetitive):
    """The window of eqs. 25/27/29: the pass of a non-repetitive task, the last iteration of a repetitive
    one (the last pass whose target moved)."""
    moved = np.unique(passes[moving & (passes >= 0)])
    if not len(moved):
        return np.zeros(len(passes), bool)
    return pass_window(passes, moving, int(moved[-1]) if repetitive else int(moved[0]))


def total_error(x_m, x_h_m, window, dt_s, axes=PLANE):
    """E = int ||x - x_h|| dt over the window [m s] (eq. 29)."""
    e = np.asarray(x_m)[window][:, axes] - np.asarray(x_h_m)[window][:, axes]
    return float(np.sum(np.linalg.norm(e, axis=1)) * dt_s)


def path_error(x_m, shape_m, window, dt_s, axes=PLANE):
    """E_path = int ||x - the nearest point of the shape|| dt over the window [m s]: the error against a reference shape
    given as a polyline (its points [m] in order along it, e.g. the target's positions over its passes), in the plane:
    the nearest vertex, then the nearer of its two segments."""
    from scipy.spatial import cKDTree

    shape, x = np.asarray(shape_m)[:, axes], np.asarray(x_m)[window][:, axes]
    _, j = cKDTree(shape).query(x)
    best = np.linalg.norm(x - shape[j], axis=1)
    for a, b in ((np.maximum(j - 1, 0), j), (j, np.minimum(j + 1, len(shape) - 1))):
        seg = shape[b] - shape[a]
        L2 = np.sum(seg * seg, axis=1)
        u = np.clip(np.sum((x - shape[a]) * seg, axis=1) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(x - shape[a] - u[:, None] * seg, axis=1))
    return float(np.sum(best) * dt_s)


def effort(f_h_N, v_m_s, window, dt_s, axes=PLANE):
    """J = int |f_h' v| dt over the window [J] (eq. 25; eq. 27 when the window is the last iteration)."""
    f, v = np.asarray(f_h_N)[window][:, axes], np.asarray(v_m_s)[window][:, axes]
    return float(np.sum(np.abs(np.sum(f * v, axis=1))) * dt_s)


def improvement_percent(reference, other):
    """P_E or P_F (eqs. 30-31) from the values of the control-off condition and another's, per trial:
    ratio of means, 100 (mean(reference) - mean(other)) / mean(reference); plus the paired per-trial ratios'
    mean and standard deviation (nan when the trials do not pair up)."""
    ref, oth = np.asarray(reference, float), np.asarray(other, float)
    if not len(ref) or not len(oth):  # a condition without valid runs
        return float("nan"), float("nan"), float("nan")
    p = 100.0 * (np.mean(ref) - np.mean(oth)) / np.mean(ref)
    if len(ref) != len(oth) or not len(ref):
        return float(p), float("nan"), float("nan")
    paired = 100.0 * (ref - oth) / ref
    return float(p), float(np.mean(paired)), float(np.std(paired))


def run_metrics(log, repetitive, dt_s=panda.CONTROL_PERIOD_S):
    """E, J and the diagnostics of one run. log: per-step arrays passes, moving, x, x_h, f_h, v (n x 3), and x_r
    (eq. 5's reference, for E_r of eq. 13) when there is one. E_path's reference shape: the target's positions over
    every pass's movement (each pass traces the same shape)."""
    passes, moving = np.asarray(log["passes"]), np.asarray(log["moving"], bool)
    w = task_window(passes, moving, repetitive)
    if not np.any(w):
        raise ValueError("the human target never moved: no task window")
    x, x_h, f_h, v = (np.asarray(log[k]) for k in ("x", "x_h", "f_h", "v"))
    e = np.linalg.norm(x[:, PLANE] - x_h[:, PLANE], axis=1)
    res = {
        "E": total_error(x, x_h, w, dt_s),
        "J": effort(f_h, v, w, dt_s),
        "E_3d": total_error(x, x_h, w, dt_s, (0, 1, 2)),
        "J_3d": effort(f_h, v, w, dt_s, (0, 1, 2)),
        "window_s": float(np.sum(w) * dt_s),
        "rms_err_mm": float(1e3 * np.sqrt(np.mean(e[w] ** 2))),
        "f_h_mean_N": float(np.mean(np.linalg.norm(f_h[w][:, PLANE], axis=1))),
        "speed_mean_m_s": float(np.mean(np.linalg.norm(v[w][:, PLANE], axis=1))),
    }
    shape = x_h[moving & (passes >= 0)]
    res["E_path"] = path_error(x, shape, w, dt_s)
    if "x_r" in log:
        res["E_r"] = total_error(x, np.asarray(log["x_r"]), w, dt_s)
    if repetitive:
        moved = [int(k) for k in np.unique(passes[moving & (passes >= 0)])]
        wins = [pass_window(passes, moving, k) for k in moved]
        res["E_pass"] = [total_error(x, x_h, pw, dt_s) for pw in wins]
        res["E_path_pass"] = [path_error(x, shape, pw, dt_s) for pw in wins]
        res["J_pass"] = [effort(f_h, v, pw, dt_s) for pw in wins]
        res["pass_s"] = [float(np.sum(pw) * dt_s) for pw in wins]
        res["E_first"], res["E_last"] = res["E_pass"][0], res["E_pass"][-1]
        res["E_path_first"], res["E_path_last"] = res["E_path_pass"][0], res["E_path_pass"][-1]
    return res, w
