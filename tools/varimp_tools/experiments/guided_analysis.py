"""Paper 2's runs, measured: a run's row of metrics.json from its logs (pure functions of its arrays, beside
varimp_tools.guided_metrics's paper metrics): validity, E and J, the human's peak force, the work budget on the
motion, and the learned against the applied disturbance."""

import numpy as np

from varimp_tools import guided_metrics, panda
from varimp_tools.experiments.guided_plan import Job
from varimp_tools.experiments.guided_run import load, validity
from varimp_tools.run_log import LogError


def longest_run(mask):
    """Length of the longest run of True in a boolean array [samples]."""
    best = cur = 0
    for b in mask:
        cur = cur + 1 if b else 0
        best = max(best, cur)
    return best


def work_budget(f_h, v, d, u, d_hat, dt):
    """Work on the arm's motion in the measured window [J]: the human's, split into driving (f_h' v > 0) and
    braking (< 0; J = drive + brake), the environment's (field or contact), the law's u and of it the learned
    compensation -d^ (the rest is the assistive -K_e e')."""
    p_h = np.sum(f_h * v, axis=1)
    return {
        "W_h_drive_J": float(np.sum(p_h[p_h > 0]) * dt),
        "W_h_brake_J": float(-np.sum(p_h[p_h < 0]) * dt),
        "W_env_J": float(np.sum(d * v) * dt),
        "W_law_J": float(np.sum(u * v) * dt),
        "W_dhat_J": float(-np.sum(d_hat * v) * dt),
    }


def eq6_fit_residual(x, v, d):
    """Relative residual of the best constant eq. 6 model d = K x + K_v x' + k_p (least squares over the
    window): the part of the applied disturbance no constant visco-elastic model explains."""
    A = np.hstack([x, v, np.ones((len(x), 1))])
    coef, *_ = np.linalg.lstsq(A, d, rcond=None)
    return float(np.sqrt(np.sum((A @ coef - d) ** 2) / np.sum(d**2)))


def lag_s(d, d_hat, dt, max_s=2.0):
    """The delay [s] of d^ behind d that best aligns them (cross-correlation over 0..max_s)."""
    n = min(int(max_s / dt), len(d) // 2)
    scores = [np.mean(np.sum(d[: len(d) - k] * d_hat[k:], axis=1)) for k in range(0, n, 10)]
    return float(10 * dt * int(np.argmax(scores))) if scores else 0.0


def disturbance_learned(L, w, d, d_hat, v, moved, repetitive, dt):
    """|d^ - d| / |d| over the window's halves (and each iteration), the best eq. 6 fit and d^'s lag."""
    P = list(guided_metrics.PLANE)
    idx = np.flatnonzero(w)
    first, second = idx[: len(idx) // 2], idx[len(idx) // 2 :]
    if np.sum(d[second] ** 2) <= 0:
        return {}
    rel = lambda i: float(np.sqrt(np.sum((d_hat[i] - d[i]) ** 2) / np.sum(d[i] ** 2)))
    res = {
        "d_hat_rel_err_first": rel(first),
        "d_hat_rel_err": rel(second),
        "d_fit_rel_err": eq6_fit_residual(L["x"][second][:, P], v[second], d[second]),
        "d_hat_lag_s": lag_s(d[second], d_hat[second], dt),
    }
    if repetitive:  # each iteration's learned-disturbance error (paper 2, V-B: d^ "converges to the actual values")
        res["d_hat_rel_err_pass"] = [
            rel(np.flatnonzero(guided_metrics.pass_window(L["passes"], L["moving"], k))) for k in moved
        ]
    return res


def metrics(job, repetitive, cfg):
    """Validity, the paper's metrics (varimp_tools.guided_metrics) and the diagnostics behind the verdicts."""
    tm, gt, at, L = load(job)
    res = validity(job, tm, gt, at)
    m, w = guided_metrics.run_metrics(L, repetitive)
    res.update(m)
    dt = panda.CONTROL_PERIOD_S
    P = list(guided_metrics.PLANE)
    f_h, v, d, u, d_hat = (L[k][:, P] for k in ("f_h", "v", "d", "u", "d_hat"))
    res["iterations_counted"] = int(L["iteration"][-1])
    res["F_net_mean_N"] = float(np.mean(np.linalg.norm((d + u)[w], axis=1)))  # what the human must counter
    res["d_mean_N"] = float(np.mean(np.linalg.norm(d[w], axis=1)))
    res["K_h_N_m"] = float(job.K_h_N_m)
    # the human's largest force in the plane over the run, beside the applied disturbance's (the 60 N bound)
    res["f_h_peak_N"] = float(np.max(np.linalg.norm(f_h, axis=1)))
    res["d_peak_N"] = float(np.max(np.linalg.norm(d, axis=1)))
    res["human_K_N_m"] = (job.plant or {}).get("human_K_N_m", [float("nan")] * 3)[:2]  # co-contraction included
    moved = [int(k) for k in np.unique(L["passes"][L["moving"] & (L["passes"] >= 0)])]
    if repetitive:
        slow = np.linalg.norm(L["v"], axis=1) < cfg["guided"]["iteration_speed_m_s"]
        # the still spell after each pass but the last: from the end of its movement to the next one's start
        res["still_run_s"] = [
            longest_run(slow[(L["passes"] == k) & ~guided_metrics.pass_window(L["passes"], L["moving"], k)]) * dt
            for k in moved[:-1]
        ]
    res.update(work_budget(f_h[w], v[w], d[w], u[w], d_hat[w], dt))
    if job.law in ("adaptive", "ilc"):
        res.update(disturbance_learned(L, w, d, d_hat, v, moved, repetitive, dt))
    return res, (L["t"], np.linalg.norm((L["x"] - L["x_h"])[:, P], axis=1), d, d_hat, w)


def job_from_record(r):
    """A Job as plan.json holds it (its practice by name)."""
    fields = Job.__dataclass_fields__
    return Job(**{k: v for k, v in r.items() if k in fields and k != "practised_after"})


def job_metrics(record, repetitive, configs):
    """One run's row of metrics.json and its series for the figures (None for a run that left no logs)."""
    job = job_from_record(record)
    head = {"name": job.name, "law": job.law, "subject": job.subject, "trial": job.trial, "level": job.level}
    if job.unpractised:
        head["unpractised"] = True
    if job.run_error:
        return {**head, **validity(job, None, None, None)}, None
    cfg = configs[job.law]
    try:
        m, s = metrics(job, repetitive, cfg)
    except LogError as e:
        return {**head, "valid": False, "invalid_reason": f"logs unreadable: {e}", "wrench_refused_steps": 0}, None
    return {**head, **m, "iteration_still_s": cfg["guided"]["iteration_still_s"]}, s
