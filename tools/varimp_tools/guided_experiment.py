"""Paper 2's experiments (Sections V-VI) on the simulated Panda: simulated subjects guide the robot
(the plant's operator model, eq. 2) through virtual fields, carving and grinding, under control off, the
velocity-based law (eq. 24) and impedance learning (eqs. 11-12 non-repetitive, 20-21 repetitive).
Every run is logged to LCM log files (telemetry and ground truth, file:// URLs) and every number and
figure comes from the logs.

    python -m varimp_tools.guided_experiment run    --experiment field_nonrep --out out/field_nonrep
    python -m varimp_tools.guided_experiment report --out out/field_nonrep
    python -m varimp_tools.guided_experiment all    --out out          (every experiment, one pool of runs)

Each run's plant and controller talk CAN over a bus of their own in shared memory (--bus shm, the default:
no network, runs anywhere); --bus udpmc takes udp_multicast instead (inside tests/run_isolated.sh --netns).
Lock-step runs give the same logs on either (tests/bus/test_determinism.py).
Experiments: field_nonrep, field_rep, levels_nonrep, levels_rep, carving, grinding. Subjects differ in
arm stiffness and viscosity and in their pace; trials in their pass-to-pass timing (seeded).
Metrics: total error E = int |x - x_h| dt (eq. 29), effort J = int |f_h' v| dt (eq. 25; eq. 27: the
last iteration of repetitive tasks), P_E and P_F against control off (eqs. 30-31), and the learned
against the applied disturbance."""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import tomli_w

from varimp_tools import add_version, claims, guided_metrics, locations, run_validity, strict_json, view
from varimp_tools.progress import Progress
from varimp_tools.logged_run import BUSES, RunFailed, map_on_buses, run_logged
from varimp_tools.run_log import LogError, read_run, select_rows

EXPERIMENTS = {
    # name: (scene, laws, repetitive, levels)
    "field_nonrep": ("field_linear.toml", ("off", "velocity", "adaptive"), False, None),
    "field_rep": ("field_periodic.toml", ("off", "velocity", "ilc"), True, None),
    "levels_nonrep": ("field_linear.toml", ("off", "velocity", "adaptive"), False, (1, 2, 3, 4, 5)),
    "levels_rep": ("field_periodic.toml", ("off", "velocity", "ilc"), True, (1, 2, 3, 4, 5)),
    "carving": ("carving.toml", ("off", "velocity", "adaptive"), False, None),
    "grinding": ("grinding.toml", ("off", "velocity", "ilc"), True, None),
}
LAW_NAMES = {"off": "control off", "velocity": "velocity-based", "adaptive": "impedance learning (adaptive)",
             "ilc": "impedance learning (iterative)"}


def fail(msg):
    print(f"guided_experiment: {msg}", file=sys.stderr)
    sys.exit(1)


def subjects(n, seed):
    """Per-subject arm impedance and pace (seeded): K_h ~ 300 N/m +-20 %, K_hv ~ 30 Ns/m +-20 %, pace +-10 %."""
    rng = np.random.default_rng(seed)
    return [{"K_h_N_m": float(300 * rng.uniform(0.8, 1.2)), "K_hv_Ns_m": float(30 * rng.uniform(0.8, 1.2)),
             "pace": float(rng.uniform(0.9, 1.1))} for _ in range(n)]


def resolved(program, flag, path):
    """A scene (varimp_plant) or controller config (varimp_ctrl) as the program resolves it, as data."""
    p = subprocess.run([str(locations.program(program)), flag, str(path), "--check"], capture_output=True, text=True)
    if p.returncode != 0:
        fail(p.stderr.strip())
    return tomllib.loads(p.stdout)


def subject_scene(s, subject, trial_seed, level):
    """The resolved base scene with the subject's arm and pace, the trial's seed and the field level."""
    s = json.loads(json.dumps(s))  # deep copy
    h = s["human"]
    if h["source"] != "model":
        fail("the base scene's human.source must be \"model\" (the simulated subject)")
    h["K_h_N_m"], h["K_hv_Ns_m"], h["seed"] = subject["K_h_N_m"], subject["K_hv_Ns_m"], trial_seed
    h["period_s"] = h["period_s"] * subject["pace"]
    s["scene"]["duration_s"] = h["start_s"] + h["iterations"] * (h["period_s"] * 1.25 + h["pause_s"]) + 1.0
    if level is not None:
        s["field"]["level"] = level
    return s


def run_one(job, can_uri, rrd=False):
    """One logged run over can_uri; a program that fails makes the run invalid, it does not stop the experiment.
    rrd: also a rerun recording beside the logs (varimp-view)."""
    try:
        job["plant"], job["ctrl"] = run_logged(can_uri, job["scene"], job["config"], job["log"])
    except RunFailed as e:
        job["run_error"] = str(e)
        return
    if rrd:
        job["rrd"] = str(pathlib.Path(job["log"]["telemetry"]).with_name(f"{job['name']}.rrd"))
        view.record(list(job["log"].values()), job["rrd"])


def plan(experiment, out, n_subjects, trials, seed, scene_path=None, configs_path=None):
    """The experiment's runs (jobs, each with its scene file written under out/runs) and its plan."""
    base, laws, repetitive, levels = EXPERIMENTS[experiment]
    base = pathlib.Path(scene_path) if scene_path else locations.data("scenes") / base
    config_dir = pathlib.Path(configs_path) if configs_path else locations.data("configs")
    out = pathlib.Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    subs = subjects(n_subjects, seed)
    scene = resolved("varimp_plant", "--scene", base)
    configs = {law: resolved("varimp_ctrl", "--config", config_dir / f"paper2_{law}.toml") for law in laws}
    jobs = []
    for level in levels or (None,):
        for si, sub in enumerate(subs):
            for trial in range(trials):
                s = subject_scene(scene, sub, 1000 * si + trial + 1, level)
                for law in laws:
                    name = f"{'' if level is None else f'L{level}_'}s{si + 1}_t{trial + 1}_{law}"
                    path = out / "runs" / f"{name}.scene.toml"
                    path.write_text(tomli_w.dumps(s))
                    jobs.append({"name": name, "law": law, "subject": si + 1, "trial": trial + 1, "level": level,
                                 "K_h_N_m": sub["K_h_N_m"], "passes": s["human"]["iterations"],
                                 "scene": str(path), "config": str(config_dir / f"paper2_{law}.toml"),
                                 "log": {k: str(out / "runs" / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}})
    return jobs, {"experiment": experiment, "repetitive": repetitive, "laws": list(laws), "levels": list(levels or []),
                  "subjects": subs, "trials": trials, "base_scene": str(base), "scene": scene, "configs": configs}


def check(job):
    """The run's validity from its logs, into the job."""
    try:
        tm, gt, at, _ = load(job) if "run_error" not in job else (None, None, None, None)
        job.update(validity(job, tm, gt, at))
    except LogError as e:
        job.update({"valid": False, "invalid_reason": f"logs unreadable: {e}", "wrench_refused_steps": 0})


def execute(jobs, workers, rrd, label, bus="shm"):
    """Every job on one pool of `workers` runs at a time, each on its own bus (logged_run.map_on_buses), checked as
    it ends (the longest first, so that no long run starts last and runs alone)."""
    bar = Progress(len(jobs), "run", label)

    def work(job, can_uri):
        run_one(job, can_uri, rrd)
        check(job)
        bar.step()

    longest_first = sorted(jobs, key=lambda j: -tomllib.loads(pathlib.Path(j["scene"]).read_text())["scene"]["duration_s"])
    with bar:
        map_on_buses(work, longest_first, workers, bus)


def finish(out, meta, jobs, wall_s):
    strict_json.write(pathlib.Path(out) / "plan.json", {**meta, "jobs": jobs, "wall_s": wall_s})


def cmd_run(a):
    if a.experiment not in EXPERIMENTS:
        fail(f"--experiment must be one of {', '.join(EXPERIMENTS)}")
    t0 = time.monotonic()
    jobs, meta = plan(a.experiment, a.out, a.subjects, a.trials, a.seed, a.scene, a.configs)
    execute(jobs, a.workers, a.rrd, a.experiment, a.bus)
    print(f"guided_experiment: {len(jobs)} runs in {time.monotonic() - t0:.0f} s", flush=True)
    finish(a.out, meta, jobs, time.monotonic() - t0)
    return invalid_exit(jobs, a.allow_invalid)


# paper 2's design: 6 subjects x 5 trials; the level sweeps with 1 subject (5 trials at each level)
ALL_SUBJECTS = {"levels_nonrep": 1, "levels_rep": 1}


def cmd_all(a):
    """Every experiment's runs on one pool (out/<experiment>/ each, as `run` writes it)."""
    t0 = time.monotonic()
    planned = {e: plan(e, pathlib.Path(a.out) / e, ALL_SUBJECTS.get(e, 6), a.trials, a.seed, configs_path=a.configs)
               for e in EXPERIMENTS}
    jobs = [j for js, _ in planned.values() for j in js]
    execute(jobs, a.workers, a.rrd, "all", a.bus)
    wall_s = time.monotonic() - t0
    for e, (js, meta) in planned.items():
        finish(pathlib.Path(a.out) / e, meta, js, wall_s)
        bad = sum(not j["valid"] for j in js)
        print(f"guided_experiment: {e}: {len(js)} runs, {bad} invalid", flush=True)
    print(f"guided_experiment: {len(jobs)} runs of {len(planned)} experiments in {wall_s:.0f} s", flush=True)
    return invalid_exit(jobs, a.allow_invalid)


def invalid_exit(rows, allow):
    return run_validity.exit_code("guided_experiment", [(r["name"], r) for r in rows], allow)


# ---- analysis (from the logs) ----

def load(job):
    """The run's per-step arrays on the ground-truth steps the controller answered (varimp_tools.run_log)."""
    tm, gt, at = read_run(job["log"])  # LogError: the caller makes the run invalid
    ok = at >= 0
    g, t = select_rows(gt, at[ok]), select_rows(tm, ok)  # the answered steps of ground truth and telemetry
    return tm, gt, at, {"t": g["sim_time_s"], "passes": g["human_pass"], "moving": g["human_target_moving"] != 0,
                        "x": g["O_p_TCP_m"] - g["O_p_task_origin_m"], "x_h": g["O_p_human_target_m"] - g["O_p_task_origin_m"],
                        "f_h": g["O_W_human"][:, :3], "v": g["O_v_TCP"][:, :3],
                        "d": np.where(np.any(g["O_W_disturbance"][:, :3] != 0, axis=1, keepdims=True),
                                      g["O_W_disturbance"][:, :3], g["O_W_contact"][:, :3]),
                        "u": t["O_u_N"], "d_hat": t["O_d_hat_N"], "iteration": t["iteration"]}


def validity(job, tm, gt, at):
    """The run's validity (varimp_tools.run_validity), the task being the human's passes, all of them done."""
    if "run_error" in job:
        return {"valid": False, "invalid_reason": job["run_error"], "wrench_refused_steps": 0}
    n = int(job["passes"])
    done = int(gt["human_pass"][-1]) >= n
    return run_validity.check(tm, gt, at, job.get("ctrl", {}), job.get("plant", {}),
                              (done, f"the human's target ended in pass {int(gt['human_pass'][-1]) + 1} of {n}"))


def metrics(job, repetitive, cfg):
    """Validity, the paper's metrics (varimp_tools.guided_metrics) and the diagnostics behind the verdicts."""
    tm, gt, at, L = load(job)
    res = validity(job, tm, gt, at)
    m, w = guided_metrics.run_metrics(L, repetitive)
    res.update(m)
    dt = 1e-3
    P = list(guided_metrics.PLANE)
    f_h, v, d, u, d_hat = (L[k][:, P] for k in ("f_h", "v", "d", "u", "d_hat"))
    res["iterations_counted"] = int(L["iteration"][-1])
    res["F_net_mean_N"] = float(np.mean(np.linalg.norm((d + u)[w], axis=1)))   # what the human must counter
    res["d_mean_N"] = float(np.mean(np.linalg.norm(d[w], axis=1)))
    res["K_h_N_m"] = float(job["K_h_N_m"])
    if repetitive:
        slow = np.linalg.norm(L["v"], axis=1) < cfg["guided"]["iteration_speed_m_s"]
        moved = [int(k) for k in np.unique(L["passes"][L["moving"] & (L["passes"] >= 0)])]
        # the still spell after each pass but the last: from the end of its movement to the next one's start
        res["still_run_s"] = [longest_run(slow[(L["passes"] == k) & ~guided_metrics.pass_window(L["passes"], L["moving"], k)]) * dt
                              for k in moved[:-1]]
    res.update(work_budget(f_h[w], v[w], d[w], u[w], d_hat[w], dt))
    idx = np.flatnonzero(w)
    first, second = idx[: len(idx) // 2], idx[len(idx) // 2:]
    if job["law"] in ("adaptive", "ilc") and np.sum(d[second] ** 2) > 0:
        rel = lambda i: float(np.sqrt(np.sum((d_hat[i] - d[i]) ** 2) / np.sum(d[i] ** 2)))
        res["d_hat_rel_err_first"], res["d_hat_rel_err"] = rel(first), rel(second)
        res["d_fit_rel_err"] = eq6_fit_residual(L["x"][second][:, P], v[second], d[second])
        res["d_hat_lag_s"] = lag_s(d[second], d_hat[second], dt)
    return res, (L["t"], np.linalg.norm((L["x"] - L["x_h"])[:, P], axis=1), d, d_hat, w)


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
    return {"W_h_drive_J": float(np.sum(p_h[p_h > 0]) * dt), "W_h_brake_J": float(-np.sum(p_h[p_h < 0]) * dt),
            "W_env_J": float(np.sum(d * v) * dt), "W_law_J": float(np.sum(u * v) * dt),
            "W_dhat_J": float(-np.sum(d_hat * v) * dt)}


def eq6_fit_residual(x, v, d):
    """Relative residual of the best constant eq. 6 model d = K x + K_v x' + k_p (least squares over the
    window): the part of the applied disturbance no constant visco-elastic model explains."""
    A = np.hstack([x, v, np.ones((len(x), 1))])
    coef, *_ = np.linalg.lstsq(A, d, rcond=None)
    return float(np.sqrt(np.sum((A @ coef - d) ** 2) / np.sum(d ** 2)))


def lag_s(d, d_hat, dt, max_s=2.0):
    """The delay [s] of d^ behind d that best aligns them (cross-correlation over 0..max_s)."""
    n = min(int(max_s / dt), len(d) // 2)
    scores = [np.mean(np.sum(d[: len(d) - k] * d_hat[k:], axis=1)) for k in range(0, n, 10)]
    return float(10 * dt * int(np.argmax(scores))) if scores else 0.0


def values(rows, law, key, level=None, subject=None):
    """key over the valid runs of a law (and level, subject)."""
    return [r[key] for r in rows if r["valid"] and r["law"] == law and r["level"] == level and key in r
            and (subject is None or r["subject"] == subject)]


def samples(rows, law, key, level=None):
    """The independent samples of key for a verdict: one mean per subject (a subject's trials are repeated measures,
    identical where the scene has no timing variation), or with a single subject its trials."""
    subs = sorted({r["subject"] for r in rows if r["valid"] and r["law"] == law and r["level"] == level and key in r})
    if len(subs) < 2:
        return values(rows, law, key, level)
    return [float(np.mean(values(rows, law, key, level, s))) for s in subs]


def mean(rows, law, key, level=None, subject=None):
    v = values(rows, law, key, level, subject)
    return float(np.mean(v)) if v else float("nan")


def sample_mean(rows, law, key, level=None):
    """The mean of key's samples (one per subject) as a verdict weighs them: the numbers of a claim and of its reason,
    so that they are the ones compared (linear, so a work budget's parts still add up to its J)."""
    v = samples(rows, law, key, level)
    return float(np.mean(v)) if v else float("nan")


def effort_why(rows, laws, L):
    """Why learning's J is not the lowest, read off the work budget (sample_mean)."""
    learn, out = laws[-1], []
    w = {law: {k: sample_mean(rows, law, k, L) for k in ("J", "W_h_drive_J", "W_h_brake_J", "W_env_J", "W_law_J", "W_dhat_J",
                                                   "d_hat_lag_s")} for law in laws}
    for other in laws[:-1]:
        if claims.compare(samples(rows, learn, "J", L), samples(rows, other, "J", L)) == claims.HOLDS:
            continue
        a, b = w[learn], w[other]
        out.append(f"{LAW_NAMES[other]}: J {b['J']:.3f} J vs learning {a['J']:.3f} J "
                   f"({claims.margin(samples(rows, learn, 'J', L), samples(rows, other, 'J', L), ' J', ('learning', LAW_NAMES[other]))}). Work on the motion, {LAW_NAMES[other]} / "
                   f"learning: environment {b['W_env_J']:+.3f} / {a['W_env_J']:+.3f} J, law {b['W_law_J']:+.3f} / {a['W_law_J']:+.3f} J "
                   f"(of it learning's -d^ {a['W_dhat_J']:+.3f} J), human driving {b['W_h_drive_J']:.3f} / {a['W_h_drive_J']:.3f} J "
                   f"and braking {b['W_h_brake_J']:.3f} / {a['W_h_brake_J']:.3f} J; J = |drive| + |brake|, so learning's "
                   f"{a['J'] - b['J']:+.3f} J is {a['W_h_brake_J'] - b['W_h_brake_J']:+.3f} J of braking and "
                   f"{a['W_h_drive_J'] - b['W_h_drive_J']:+.3f} J of driving"
                   + (f"; d^ lags d by {a['d_hat_lag_s']:.2f} s" if np.isfinite(a["d_hat_lag_s"]) else ""))
    return "; ".join(out)


def error_why(rows, laws, L):
    """Why learning's E is not the lowest: the net force of environment and law that the human's arm must
    hold against (|d + u| in the plane), and the deflection it gives a K_h arm (sample_mean)."""
    learn, out = laws[-1], []
    for other in laws[:-1]:
        if claims.compare(samples(rows, learn, "E", L), samples(rows, other, "E", L)) == claims.HOLDS:
            continue
        f = {law: sample_mean(rows, law, "F_net_mean_N", L) for law in (learn, other)}
        K = sample_mean(rows, learn, "K_h_N_m", L)
        out.append(f"{LAW_NAMES[other]}: E {sample_mean(rows, other, 'E', L):.4f} vs learning {sample_mean(rows, learn, 'E', L):.4f} m s "
                   f"({claims.margin(samples(rows, learn, 'E', L), samples(rows, other, 'E', L), ' m s', ('learning', LAW_NAMES[other]))}); "
                   f"the net force of environment and law on the arm |d + u| averages {f[other]:.2f} N under {LAW_NAMES[other]} "
                   f"and {f[learn]:.2f} N with learning (applied |d| {sample_mean(rows, learn, 'd_mean_N', L):.2f} N), which a "
                   f"{K:.0f} N/m arm yields to by {1e3 * f[other] / K:.1f} / {1e3 * f[learn] / K:.1f} mm; RMS error "
                   f"{sample_mean(rows, other, 'rms_err_mm', L):.1f} / {sample_mean(rows, learn, 'rms_err_mm', L):.1f} mm")
    return "; ".join(out)


def fmt(rows, laws, key, L=None, spec=".4f"):
    """Each law's key as its verdict compares it (sample_mean)."""
    return ", ".join(f"{LAW_NAMES[l]} " + claims.num(sample_mean(rows, l, key, L), spec) for l in laws)


def paper2_claims(rows, laws, levels, repetitive):
    """Paper 2's claims on the valid runs' metrics (varimp_tools.claims), each with its numbers and, where it
    does not hold, a reason from the data."""
    learn, others = laws[-1], laws[:-1]
    out = []

    def lowest(key, L=None):
        return claims.lowest(samples(rows, learn, key, L), [samples(rows, o, key, L) for o in others])

    if levels:
        for key, label, sel, why in (("J", "lower effort J than velocity-based and control off at every level", levels, effort_why),
                                     ("E", "lower total error E than velocity-based and control off at L >= 3",
                                      [L for L in levels if L >= 3], error_why)):
            per = {L: lowest(key, L) for L in sel}
            p = {law: [guided_metrics.improvement_percent(values(rows, "off", key, L), values(rows, law, key, L))[0]
                       for L in sel] for law in others[1:] + [learn]}
            nums = f"P_{'F' if key == 'J' else 'E'} learning " + ", ".join(f"L{L} {claims.num(v, '.0f')}" for L, v in zip(sel, p[learn])) \
                + " % vs velocity-based " + ", ".join(claims.num(v, ".0f") for v in p[others[-1]]) + " %; per level: " \
                + ", ".join(f"L{L} {o}" for L, o in per.items())
            unmeasured = [L for L, o in per.items() if o == claims.NOT_MEASURED]
            if unmeasured:
                nums += "; not measured at " + ", ".join(
                    f"L{L} (valid runs: " + ", ".join(f"{LAW_NAMES[l]} {len(values(rows, l, key, L))}" for l in laws) + ")"
                    for L in unmeasured)
            measured = [o for o in per.values() if o != claims.NOT_MEASURED]
            reasons = [f"at L{L}: {why(rows, laws, L)}" for L, o in per.items() if o in (claims.FAILS, claims.NO_DIFF)]
            out.append(claims.claim(f"impedance learning has {label}" + (" (of the levels measured)" if unmeasured and measured else ""),
                                    claims.all_of(measured) if measured else claims.NOT_MEASURED, nums, "; ".join(reasons)))
        return out
    out.append(claims.claim("impedance learning has the lowest total error E (eq. 29)", lowest("E"), fmt(rows, laws, "E") + " m s",
                            error_why(rows, laws, None)))
    out.append(claims.claim(f"impedance learning needs the least effort J (eq. {27 if repetitive else 25})", lowest("J"),
                            fmt(rows, laws, "J") + " J", effort_why(rows, laws, None)))
    if repetitive:
        first, last = samples(rows, learn, "E_first"), samples(rows, learn, "E_last")
        runs = [r for r in rows if r["valid"] and r["law"] == learn and r["level"] is None]
        n = min(len(r["E_pass"]) for r in runs) if runs else 0
        # each iteration's E weighed as E_first and E_last are in the verdict (sample_mean)
        per_iteration = [sample_mean([{**r, "E_k": r["E_pass"][k]} for r in runs], learn, "E_k") for k in range(n)]
        nums = (f"E per iteration {', '.join(f'{e:.4f}' for e in per_iteration)} m s; iterations "
                f"counted {mean(rows, learn, 'iterations_counted'):.1f} of {n}")
        still = [min(r["still_run_s"]) for r in runs if r["still_run_s"]]
        thr = next((r["iteration_still_s"] for r in runs), float("nan"))
        why = (f"the shortest still spell between passes is {min(still):.2f} s against the {thr} s iteration rule, so "
               f"iterations ran together" if still and min(still) < thr else
               f"learning's last-iteration E {np.mean(last):.4f} m s vs first {np.mean(first):.4f} m s: "
               + claims.margin(last, first, " m s", ("the last", "the first")))
        out.append(claims.claim("with impedance learning the last iteration's error is below the first's",
                                claims.compare(last, first), nums, why))
    rel, rel_first = samples(rows, learn, "d_hat_rel_err"), samples(rows, learn, "d_hat_rel_err_first")
    if rel:
        fit = mean(rows, learn, "d_fit_rel_err")
        # the means the verdict compares, to a tenth: a measurable 2 % of 58 % is 1.2 points
        nums = (f"|d^ - d| / |d| {100 * np.mean(rel_first):.1f} % in the first half of the task window, "
                f"{100 * np.mean(rel):.1f} % in the second")
        why = (f"the best constant eq. 6 model d = K x + K_v x' + k_p fitted to the applied disturbance over the second half "
               f"leaves {100 * fit:.0f} % of it unexplained, and d^ lags d by {mean(rows, learn, 'd_hat_lag_s'):.2f} s")
        out.append(claims.claim("the learned disturbance approaches the applied one (error lower in the second half)",
                                claims.compare(rel, rel_first), nums, why))
    return out


def work_table(rows, laws, levels):
    """The work budget on the arm's motion per law (and level) over the task window [J]."""
    lvl = levels != [None]
    keys = ("J", "W_h_drive_J", "W_h_brake_J", "W_env_J", "W_law_J", "W_dhat_J")
    lines = ["", "## Work on the arm's motion over the task window [J] (mean over valid trials)", "",
             "| " + ("level | " if lvl else "") + "law | J | human drives | human brakes | environment | law's u | of it -d^ |",
             "|---" * (7 + lvl) + "|"]
    for L in levels:
        for law in laws:
            lines.append("| " + (f"{L} | " if lvl else "") + f"{LAW_NAMES[law]} | "
                         + " | ".join(claims.num(mean(rows, law, k, L), "+.3f") for k in keys) + " |")
    return lines


def mean_std(rows, law, key, L=None):
    v = values(rows, law, key, L)
    return (float(np.mean(v)), float(np.std(v))) if v else (float("nan"), float("nan"))


def job_metrics(job, repetitive, configs):
    """One run's row of metrics.json and its series for the figures (None for a run that left no logs)."""
    head = {k: job[k] for k in ("name", "law", "subject", "trial", "level")}
    if "run_error" in job:
        return {**head, **validity(job, None, None, None)}, None
    cfg = configs[job["law"]]
    try:
        m, s = metrics(job, repetitive, cfg)
    except LogError as e:
        return {**head, "valid": False, "invalid_reason": f"logs unreadable: {e}", "wrench_refused_steps": 0}, None
    return {**head, **m, "iteration_still_s": cfg["guided"]["iteration_still_s"]}, s


def cmd_report(a):
    out = pathlib.Path(a.out)
    if not (out / "plan.json").exists():
        fail(f"{out / 'plan.json'}: no runs yet (guided_experiment run)")
    plan = json.loads((out / "plan.json").read_text())
    rep, laws = plan["repetitive"], plan["laws"]
    learn = laws[-1]
    rows, series = [], {}
    with ProcessPoolExecutor(max_workers=a.workers) as pool:  # reading the logs is the cost: one process a core
        done = list(pool.map(job_metrics, plan["jobs"], [rep] * len(plan["jobs"]), [plan["configs"]] * len(plan["jobs"])))
    for job, (row, s) in zip(plan["jobs"], done):
        rows.append(row)
        if s is not None and row["valid"]:
            series.setdefault((job["level"], job["law"]), s)  # the first valid run of each, for the figures
    strict_json.write(out / "metrics.json", rows)
    invalid = [r for r in rows if not r["valid"]]
    lines = [f"# Paper 2, {plan['experiment']}: simulated subjects on the simulated Panda", "",
             f"Base scene {pathlib.Path(plan['base_scene']).name}; {len(plan['subjects'])} subjects x {plan['trials']} trials; "
             f"laws: {', '.join(LAW_NAMES[l] for l in laws)}. E = int ||x - x_h|| dt (eq. 29) and J = int |f_h' v| dt "
             f"({'eq. 27' if rep else 'eq. 25'}) over the task window ({'the last iteration' if rep else 'the pass'}: from "
             f"the target's first to its last moving step) in the task plane (x, y: paper 2's n = 2); E_3d / J_3d: the same "
             f"window in 3-D. P_E, P_F (eqs. 30-31): ratio of the means over trials. Verdicts take one sample per subject "
             f"(a subject's trials are repeated measures"
             + (", identical here: the scene has no pass-to-pass timing variation" if not plan["scene"]["human"]["timing_variation"] else "")
             + f"), or the trials of a single subject. Mean +- std over the valid runs: "
             f"{len(rows) - len(invalid)} of {len(rows)} valid.", ""]
    if invalid:
        lines += ["## Invalid runs (excluded from every number below)", ""] + \
                 [f"- {r['name']}: {r['invalid_reason']}" for r in invalid] + [""]
    levels = plan["levels"] or [None]
    figs = []
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if plan["levels"]:
        lines += ["| level | P_E velocity [%] | P_E learning [%] | P_F velocity [%] | P_F learning [%] |"
                  " P_E / P_F learning, paired per trial [%] |", "|---|---|---|---|---|---|"]
        pe, pf = {l: [] for l in laws[1:]}, {l: [] for l in laws[1:]}
        for L in levels:
            for law in laws[1:]:
                pe[law].append(guided_metrics.improvement_percent(values(rows, "off", "E", L), values(rows, law, "E", L)))
                pf[law].append(guided_metrics.improvement_percent(values(rows, "off", "J", L), values(rows, law, "J", L)))
            c = [claims.num(v, ".1f") for v in (pe[laws[1]][-1][0], pe[learn][-1][0], pf[laws[1]][-1][0], pf[learn][-1][0],
                                                pe[learn][-1][1], pe[learn][-1][2], pf[learn][-1][1], pf[learn][-1][2])]
            lines.append(f"| {L} | {c[0]} | {c[1]} | {c[2]} | {c[3]} | {c[4]} +- {c[5]} / {c[6]} +- {c[7]} |")
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for law in laws[1:]:
            ax[0].plot(levels, [p[0] for p in pe[law]], "o-", label=LAW_NAMES[law])
            ax[1].plot(levels, [p[0] for p in pf[law]], "o-", label=LAW_NAMES[law])
        ax[0].set_ylabel("P_E [%] (eq. 30)")
        ax[1].set_ylabel("P_F [%] (eq. 31)")
        for x in ax:
            x.set_xlabel("level L")
            x.legend(fontsize=8)
        fig.suptitle("Paper 2, Fig. 6: improvement over control off at each level")
        fig.tight_layout()
        fig.savefig(out / "fig6_levels.png", dpi=110)
        plt.close(fig)
        figs.append("fig6_levels.png")
        if rep:
            lines += ["", "Iterations counted by paper 2's rule with impedance learning (mean over trials): "
                      + ", ".join(f"L{L} {claims.num(mean(rows, learn, 'iterations_counted', L), '.1f')}" for L in levels)
                      + f" of {plan['scene']['human']['iterations']} passes; shortest still spell between passes: "
                      + ", ".join(f"L{L} {claims.num(np.min([min(r['still_run_s']) for r in rows if r['valid'] and r['law'] == learn and r['level'] == L and r['still_run_s']] or [np.nan]), '.2f')} s"
                                  for L in levels)]
    else:
        lines += ["| | " + " | ".join(LAW_NAMES[l] for l in laws) + " |", "|---|" + "---|" * len(laws)]
        for key, label in (("E", "total error E [m s]"), ("J", "effort J [J]"), ("E_3d", "E_3d, 3-D [m s]"), ("J_3d", "J_3d, 3-D [J]"),
                           ("rms_err_mm", "RMS tracking error [mm]"), ("window_s", "task window [s]")):
            lines.append(f"| {label} | " + " | ".join("%s +- %s" % tuple(map(claims.num, mean_std(rows, l, key))) for l in laws) + " |")
        if rep:
            lines.append("| E first / last iteration [m s] | " + " | ".join(
                "%s / %s" % (claims.num(mean(rows, l, "E_first")), claims.num(mean(rows, l, "E_last"))) for l in laws) + " |")
        lines.append("| learned-disturbance error (second half) | " + " | ".join(
            ("%s %% +- %s %%" % tuple(claims.num(100 * x, ".0f") for x in mean_std(rows, l, "d_hat_rel_err"))) if l in ("adaptive", "ilc") else "-" for l in laws) + " |")
        for law in laws[1:]:
            pe = guided_metrics.improvement_percent(values(rows, "off", "E"), values(rows, law, "E"))
            pf = guided_metrics.improvement_percent(values(rows, "off", "J"), values(rows, law, "J"))
            lines.append(f"| P_E / P_F, {LAW_NAMES[law]} [%] | " + " | ".join(
                ("%s / %s (paired %s +- %s / %s +- %s)" % tuple(claims.num(v, ".1f") for v in (pe[0], pf[0], pe[1], pe[2], pf[1], pf[2]))
                 if l == law else "-")
                for l in laws) + " |")
        lines += ["", "Per subject (mean over trials): E [m s] / J [J]", "", "| subject | " + " | ".join(laws) + " |", "|---|" + "---|" * len(laws)]
        for si in range(1, len(plan["subjects"]) + 1):
            lines.append(f"| {si} | " + " | ".join("%s / %s" % (claims.num(mean(rows, l, "E", None, si)), claims.num(mean(rows, l, "J", None, si))) for l in laws) + " |")
    lines += ["", "## Paper 2's claims against our data", ""]
    verdicts = paper2_claims(rows, laws, plan["levels"], rep)
    strict_json.write(out / "claims.json", verdicts)
    lines += [claims.render(c) for c in verdicts]
    lines += work_table(rows, laws, levels)
    if not plan["levels"] and (None, learn) in series:
        figs += figures(out, plan, rows, series, laws)
    lines += ["", "Figures: " + ", ".join(figs) + f". Logs: runs/*.lcmlog ({len(plan['jobs'])} runs, {plan['wall_s']:.0f} s).", ""]
    (out / "report.md").write_text("\n".join(lines))
    print("\n".join(l for l in lines if l.startswith("|") or l.startswith("- ")))
    print(f"guided_experiment: report in {out / 'report.md'}")
    return invalid_exit(rows, a.allow_invalid)


def figures(out, plan, rows, series, laws):
    import matplotlib.pyplot as plt
    learn = laws[-1]
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for law in laws:
        if (None, law) in series:
            t, err, d, d_hat, w = series[(None, law)]
            ax[0].plot(t, 1e3 * err, label=LAW_NAMES[law])
    t, err, d, d_hat, w = series[(None, learn)]
    ax[0].axvspan(t[w][0], t[w][-1], color="0.9", label="task window")
    ax[1].plot(t, d[:, 0], "k-", lw=1, label="applied d_x")
    ax[1].plot(t, d_hat[:, 0], "r-", lw=1, label="learned d_x")
    ax[1].plot(t, d[:, 1], "k--", lw=1, label="applied d_y")
    ax[1].plot(t, d_hat[:, 1], "r--", lw=1, label="learned d_y")
    ax[0].set_ylabel("|x - x_h| in the plane [mm]")
    ax[1].set_ylabel("disturbance [N]")
    ax[1].set_xlabel("time [s]")
    ax[0].legend(fontsize=8)
    ax[1].legend(fontsize=8, ncol=2)
    fig.suptitle(f"Paper 2 ({plan['experiment']}): tracking error, and learned vs applied disturbance (first valid run)")
    fig.tight_layout()
    fig.savefig(out / "fig_error_disturbance.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 4))
    x = np.arange(1, len(plan["subjects"]) + 1)
    for i, law in enumerate(laws):
        ax.bar(x + 0.25 * (i - 1), [mean(rows, law, "E", None, s) for s in x], 0.25, label=LAW_NAMES[law])
    ax.set_xlabel("subject")
    ax.set_ylabel("E [m s]")
    ax.legend(fontsize=8)
    ax.set_title("Paper 2, Figs. 7 / 11: total error per subject")
    fig.tight_layout()
    fig.savefig(out / "fig_subjects.png", dpi=110)
    plt.close(fig)
    return ["fig_error_disturbance.png", "fig_subjects.png"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run an experiment and log every run")
    r.add_argument("--experiment", required=True, choices=list(EXPERIMENTS), help="the experiment")
    r.add_argument("--scene", help="base scene instead of the experiment's (any field, carving or grinding scene)")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--no-rrd", dest="rrd", action="store_false",
                   help="no rerun recording per run (default: runs/RUN.rrd beside its logs, about 1 s and 8-30 MB each)")
    r.add_argument("--subjects", type=int, default=6, help="simulated subjects (default: %(default)s)")
    r.add_argument("--trials", type=int, default=5, help="trials per subject (default: %(default)s)")
    r.add_argument("--seed", type=int, default=1, help="seed of the subjects (default: %(default)s)")
    r.add_argument("--workers", type=int, default=min(os.cpu_count() or 1, 8), help="runs in parallel (default: the cores, %(default)s)")
    r.add_argument("--configs", help="folder of the controller configs paper2_<law>.toml (default: %(default)s)")
    al = sub.add_parser("all", help="every experiment on one pool of runs (out/<experiment>/; make experiments)")
    al.add_argument("--out", required=True, help="the folder of the experiments' folders")
    al.add_argument("--rrd", action="store_true", help="a rerun recording per run too (1-3 s and 8-30 MB each; "
                    "varimp-view --log ... --save makes one from a run's logs later)")
    al.add_argument("--trials", type=int, default=5, help="trials per subject (default: %(default)s)")
    al.add_argument("--seed", type=int, default=1, help="seed of the subjects (default: %(default)s)")
    al.add_argument("--workers", type=int, default=min(os.cpu_count() or 1, 8), help="runs in parallel (default: the cores, %(default)s)")
    al.add_argument("--configs", help="folder of the controller configs paper2_<law>.toml (default: the install's)")
    from varimp_tools import sweep  # here: sweep imports this module
    w = sub.add_parser("sweep", help="a grid of runs on Dask distributed (varimp_tools.sweep)", description=sweep.__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    w.add_argument("--grid", required=True, metavar="GRID.toml", help="the grid (see varimp_tools.sweep)")
    w.add_argument("--out", required=True, help="output folder, shared by the workers")
    w.add_argument("--scheduler", default="local", help="local (a LocalCluster here), tcp://HOST:PORT, or serial")
    w.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local workers (default: cores, %(default)s)")
    p = sub.add_parser("report", help="tables and figures from the logs")
    p.add_argument("--out", required=True)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes reading the logs (default: %(default)s)")
    for x in (r, al, w):
        x.add_argument("--bus", choices=BUSES, default="shm",
                       help="the CAN link between each run's plant and controller: shm (shared memory, no network; default) "
                            "or udpmc (udp_multicast: run inside a network namespace); lock-step runs give the same logs on either")
    for x in (r, al, p):
        x.add_argument("--allow-invalid", action="store_true",
                       help="exit 0 even when runs are invalid (they are still excluded and listed)")
    a = ap.parse_args(argv)
    if a.cmd == "run":
        if not (1 <= a.subjects <= 50 and 1 <= a.trials <= 50 and 1 <= a.workers <= 8):
            r.error("--subjects and --trials in [1, 50], --workers in [1, 8]")
        return cmd_run(a)
    if a.cmd == "all":
        if not (1 <= a.trials <= 50 and 1 <= a.workers <= 8):
            al.error("--trials in [1, 50], --workers in [1, 8]")
        return cmd_all(a)
    if a.cmd == "sweep":
        if not (a.scheduler in ("local", "serial") or a.scheduler.startswith("tcp://")) or not 1 <= a.workers <= 64:
            w.error("--scheduler local, serial or tcp://HOST:PORT; --workers in [1, 64]")
        return sweep.cmd_sweep(a)
    return cmd_report(a)


if __name__ == "__main__":
    sys.exit(main())
