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

from varimp_tools import add_version, guided_metrics, locations, run_validity, strict_json, view
from varimp_tools.experiments import paper2_judge, registry, stats
from varimp_tools.experiments.paper2_claims import ERROR_KEY, ERROR_WORDS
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
# Each experiment's controller configs, configs/paper2/<set>_<law>.toml: the parameters paper 2 states for it
# (Section V-C keeps V-A's and V-B's: "The parameters ... were maintained as in Sections V.A-B").
CONFIG_SET = {"field_nonrep": "field_nonrep", "field_rep": "field_rep", "levels_nonrep": "field_nonrep",
              "levels_rep": "field_rep", "carving": "carving", "grinding": "grinding"}


def config_path(config_dir, experiment, law):
    """The controller config of an experiment's law (config_dir: a folder of <set>_<law>.toml)."""
    return pathlib.Path(config_dir) / f"{CONFIG_SET[experiment]}_{law}.toml"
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


def subject_scene(s, subject, trial_seed, level, feedforward=None):
    """The resolved base scene with the subject's arm and pace, the trial's seed, the field level and the
    feedforward the subject's practice taught (a profile file, or None: none yet)."""
    s = json.loads(json.dumps(s))  # deep copy
    h = s["human"]
    if h["source"] != "model":
        fail("the base scene's human.source must be \"model\" (the simulated subject)")
    h["K_h_N_m"], h["K_hv_Ns_m"], h["seed"] = subject["K_h_N_m"], subject["K_hv_Ns_m"], trial_seed
    h["period_s"] = h["period_s"] * subject["pace"]
    h.pop("feedforward_file", None)
    if feedforward and h["practised"]:
        h["feedforward_file"] = str(pathlib.Path(feedforward).resolve())
    s["scene"]["duration_s"] = h["start_s"] + h["iterations"] * (h["period_s"] * 1.25 + h["pause_s"]) + 1.0
    if level is not None:
        s["field"]["level"] = level
    return s


# Practice before the recorded trials (paper 2: subjects "practiced the task. Recording began when the subject
# felt confident"; Section VI: "allowed to practice until becoming familiar"): each subject practises each
# condition (and level) for PRACTICE_TRIALS trials, each teaching the operator's feedforward the next starts from
# (feedback-error learning in the state-space form of trial-by-trial adaptation, sim_plant/scene/human_practice.hpp:
# four trials reach its asymptote, 75 % of a force felt through the arm alone), with seeds of their own; the
# recorded trials start from the
# last one's. The practice runs are checked like any run; their logs are not kept (runs/practice/ keeps each
# trial's scene and learned profile).
PRACTICE_TRIALS = 4
PRACTICE_SEED = 500  # practice trial k of subject i has seed 1000 i + 500 + k (recorded trials: 1000 i + 1 ..)


def run_one(job, can_uri, rrd=False):
    """One logged run over can_uri; a program that fails makes the run invalid, it does not stop the experiment.
    rrd: also a rerun recording beside the logs (varimp-view). A practice run (job["practice_out"]) writes the
    feedforward it taught the operator there."""
    bad = next((f for f in job.get("practised_after", []) if not f["valid"]), None)
    if bad:  # a subject whose practice went wrong is not a practised subject: the first bad trial says why
        job["run_error"] = (bad["run_error"] if bad.get("run_error", "").startswith("practice trial ") else
                            f"practice trial {bad['name']} is invalid: {bad['invalid_reason']}")
        return
    try:
        args = ("--practice-out", job["practice_out"]) if "practice_out" in job else ()
        job["plant"], job["ctrl"] = run_logged(can_uri, job["scene"], job["config"], job["log"], args)
    except RunFailed as e:
        job["run_error"] = str(e)
        return
    if rrd:
        job["rrd"] = str(pathlib.Path(job["log"]["telemetry"]).with_name(f"{job['name']}.rrd"))
        view.record(list(job["log"].values()), job["rrd"])


def plan(experiment, out, n_subjects, trials, seed, scene_path=None, configs_path=None, practice_trials=PRACTICE_TRIALS):
    """The experiment's runs (jobs, each with its scene file written under out/runs), its practice runs (rounds:
    round k holds every subject's and condition's k-th practice trial) and its plan."""
    base, laws, repetitive, levels = EXPERIMENTS[experiment]
    base = pathlib.Path(scene_path) if scene_path else locations.data("scenes") / base
    config_dir = pathlib.Path(configs_path) if configs_path else locations.data("configs") / "paper2"
    out = pathlib.Path(out)
    (out / "runs" / "practice").mkdir(parents=True, exist_ok=True)
    subs = subjects(n_subjects, seed)
    scene = resolved("varimp_plant", "--scene", base)
    practice_trials = practice_trials if scene["human"]["practised"] else 0  # an unpractised operator learns nothing
    configs = {law: resolved("varimp_ctrl", "--config", config_path(config_dir, experiment, law)) for law in laws}
    jobs, rounds = [], [[] for _ in range(practice_trials)]
    for level in levels or (None,):
        for si, sub in enumerate(subs):
            for law in laws:
                config = str(config_path(config_dir, experiment, law))
                head = {"law": law, "subject": si + 1, "level": level, "K_h_N_m": sub["K_h_N_m"], "config": config}
                prefix = f"{'' if level is None else f'L{level}_'}s{si + 1}"
                feedforward, chain = None, []
                for k in range(practice_trials):
                    name = f"{prefix}_p{k + 1}_{law}"
                    s = subject_scene(scene, sub, 1000 * si + PRACTICE_SEED + k + 1, level, feedforward)
                    path = out / "runs" / "practice" / f"{name}.scene.toml"
                    path.write_text(tomli_w.dumps(s))
                    feedforward = out / "runs" / "practice" / f"{name}.feedforward.csv"
                    job = {**head, "name": name, "trial": -(k + 1), "passes": s["human"]["iterations"], "scene": str(path),
                           "practice_out": str(feedforward), "practised_after": list(chain),
                           "log": {k: str(out / "runs" / "practice" / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}}
                    rounds[k].append(job)
                    chain = [job]
                for trial in range(trials):
                    s = subject_scene(scene, sub, 1000 * si + trial + 1, level, feedforward)
                    name = f"{prefix}_t{trial + 1}_{law}"
                    path = out / "runs" / f"{name}.scene.toml"
                    path.write_text(tomli_w.dumps(s))
                    jobs.append({**head, "name": name, "trial": trial + 1, "passes": s["human"]["iterations"], "scene": str(path),
                                 "practised_after": list(chain),
                                 "log": {k: str(out / "runs" / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}})
    if levels and scene["human"]["practised"]:
        # what the unpractised operator of eq. 2 does at the top level: one trial per law, reported, no sample
        s = json.loads(json.dumps(scene))
        s["human"]["practised"] = False
        s = subject_scene(s, subs[0], 1, max(levels))
        for law in laws:
            name = f"L{max(levels)}_s1_t1_{law}_unpractised"
            path = out / "runs" / f"{name}.scene.toml"
            path.write_text(tomli_w.dumps(s))
            jobs.append({"law": law, "subject": 1, "level": max(levels), "K_h_N_m": subs[0]["K_h_N_m"], "unpractised": True,
                         "config": str(config_path(config_dir, experiment, law)), "name": name, "trial": 1,
                         "passes": s["human"]["iterations"], "scene": str(path), "practised_after": [],
                         "log": {k: str(out / "runs" / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}})
    return jobs, rounds, {"experiment": experiment, "repetitive": repetitive, "laws": list(laws), "levels": list(levels or []),
                          "subjects": subs, "trials": trials, "practice_trials": practice_trials, "base_scene": str(base),
                          "scene": scene, "configs": configs}


def check(job):
    """The run's validity from its logs, into the job."""
    try:
        tm, gt, at, _ = load(job) if "run_error" not in job else (None, None, None, None)
        job.update(validity(job, tm, gt, at))
    except LogError as e:
        job.update({"valid": False, "invalid_reason": f"logs unreadable: {e}", "wrench_refused_steps": 0})


def execute(jobs, rounds, workers, rrd, label, bus="shm"):
    """The practice rounds one after the other, then the recorded runs, each set on one pool of `workers` runs at a
    time, each run on its own bus (logged_run.map_on_buses), checked as it ends (the longest first, so that no long
    run starts last and runs alone). A practice run's logs go once it is checked."""
    bar = Progress(len(jobs) + sum(map(len, rounds)), "run", label)

    def work(job, can_uri):
        run_one(job, can_uri, rrd and "practice_out" not in job)
        check(job)
        if "practice_out" in job:
            for f in job["log"].values():
                pathlib.Path(f).unlink(missing_ok=True)
        bar.step()

    with bar:
        for runs in [*rounds, jobs]:
            longest_first = sorted(runs, key=lambda j: -tomllib.loads(pathlib.Path(j["scene"]).read_text())["scene"]["duration_s"])
            map_on_buses(work, longest_first, workers, bus)


def finish(out, meta, jobs, rounds, wall_s):
    practice = [{k: v for k, v in j.items() if k != "practised_after"} for r in rounds for j in r]
    recorded = [{**j, "practised_after": [p["name"] for p in j["practised_after"]]} for j in jobs]
    strict_json.write(pathlib.Path(out) / "plan.json", {**meta, "jobs": recorded, "practice": practice, "wall_s": wall_s})


def cmd_run(a):
    if a.experiment not in EXPERIMENTS:
        fail(f"--experiment must be one of {', '.join(EXPERIMENTS)}")
    t0 = time.monotonic()
    jobs, rounds, meta = plan(a.experiment, a.out, a.subjects, a.trials, a.seed, a.scene, a.configs, a.practice_trials)
    execute(jobs, rounds, a.workers, a.rrd, a.experiment, a.bus)
    print(f"guided_experiment: {len(jobs)} runs after {sum(map(len, rounds))} practice runs in {time.monotonic() - t0:.0f} s",
          flush=True)
    finish(a.out, meta, jobs, rounds, time.monotonic() - t0)
    return invalid_exit(jobs, a.allow_invalid)


# paper 2's design: 6 subjects x 5 trials; the level sweeps with 1 subject (5 trials at each level)
ALL_SUBJECTS = {"levels_nonrep": 1, "levels_rep": 1}


def cmd_all(a):
    """Every experiment's runs on one pool (out/<experiment>/ each, as `run` writes it)."""
    t0 = time.monotonic()
    planned = {e: plan(e, pathlib.Path(a.out) / e, ALL_SUBJECTS.get(e, 6), a.trials, a.seed, configs_path=a.configs,
                       practice_trials=a.practice_trials) for e in EXPERIMENTS}
    jobs = [j for js, _, _ in planned.values() for j in js]
    rounds = [[j for _, rs, _ in planned.values() if len(rs) > k for j in rs[k]] for k in range(a.practice_trials)]
    execute(jobs, rounds, a.workers, a.rrd, "all", a.bus)
    wall_s = time.monotonic() - t0
    for e, (js, rs, meta) in planned.items():
        finish(pathlib.Path(a.out) / e, meta, js, rs, wall_s)
        bad = sum(not j["valid"] for j in js if not j.get("unpractised"))
        print(f"guided_experiment: {e}: {len(js)} runs, {bad} invalid, after {sum(map(len, rs))} practice runs", flush=True)
    print(f"guided_experiment: {len(jobs)} runs of {len(planned)} experiments after {sum(map(len, rounds))} practice runs "
          f"in {wall_s:.0f} s", flush=True)
    return invalid_exit(jobs, a.allow_invalid)


def invalid_exit(rows, allow):
    """The runner's exit code over the recorded runs (the unpractised operator's are expected to fail: reported)."""
    return run_validity.exit_code("guided_experiment", [(r["name"], r) for r in rows if not r.get("unpractised")], allow)


# ---- analysis (from the logs) ----

def load(job):
    """The run's per-step arrays on the ground-truth steps the controller answered (varimp_tools.run_log)."""
    tm, gt, at = read_run(job["log"])  # LogError: the caller makes the run invalid
    ok = at >= 0
    g, t = select_rows(gt, at[ok]), select_rows(tm, ok)  # the answered steps of ground truth and telemetry
    return tm, gt, at, {"t": g["sim_time_s"], "passes": g["human_pass"], "moving": g["human_target_moving"] != 0,
                        "x": g["O_p_TCP_m"] - g["O_p_task_origin_m"], "x_h": g["O_p_human_target_m"] - g["O_p_task_origin_m"],
                        "x_r": t["O_p_EE_d_m"] - g["O_p_task_origin_m"],  # guided mode: eq. 5's reference in O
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
    # the human's largest force in the plane over the run, beside the applied disturbance's (the 60 N bound)
    res["f_h_peak_N"] = float(np.max(np.linalg.norm(f_h, axis=1)))
    res["d_peak_N"] = float(np.max(np.linalg.norm(d, axis=1)))
    res["human_K_N_m"] = job.get("plant", {}).get("human_K_N_m", [float("nan")] * 3)[:2]  # co-contraction included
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
        if repetitive:  # each iteration's learned-disturbance error (paper 2, V-B: d^ "converges to the actual values")
            res["d_hat_rel_err_pass"] = [rel(np.flatnonzero(guided_metrics.pass_window(L["passes"], L["moving"], k)))
                                         for k in moved]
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
    """key over the valid recorded runs of a law (and level, subject); the unpractised operator's are no sample."""
    return [r[key] for r in rows if r["valid"] and r["law"] == law and r["level"] == level and key in r
            and (subject is None or r["subject"] == subject) and not r.get("unpractised")]


def mean(rows, law, key, level=None, subject=None):
    v = values(rows, law, key, level, subject)
    return float(np.mean(v)) if v else float("nan")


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
                         + " | ".join(stats.num(mean(rows, law, k, L), "+.3f") for k in keys) + " |")
    return lines


# the report's error rows: the E the claims judge first, then the others
ERROR_ROWS = {"E": (("E", "total error E, e = x - x_h (the target) [m s]"), ("E_path", "E_path, e = distance to the path [m s]"),
                    ("E_r", "E_r, eq. 13's e = x - x_r [m s]")),
              "E_path": (("E_path", "total error E_path, e = distance to the reference shape [m s]"),
                         ("E", "E, e = x - x_h (the moving target) [m s]"), ("E_r", "E_r, eq. 13's e = x - x_r [m s]"))}


def practice_text(plan):
    """What the simulated subjects practised before the recorded trials (sentence for the report)."""
    h = plan["scene"]["human"]
    if not h["practised"]:
        return "The operator is unpractised (human.practised = false): eq. 2 with the arm's own K_h, K_hv."
    bad = [p for p in plan.get("practice", []) if not p["valid"]]
    return (f"Each subject practised each condition{' at each level' if plan['levels'] else ''} for "
            f"{plan.get('practice_trials', 0)} trials before the recorded ones (sim_plant/scene/human_practice.hpp: an internal "
            f"model of the task's forces learned trial by trial, retention {h['practice_retention']}, rate {h['practice_rate']}, "
            f"and co-contraction against the field's divergence, x {h['cocontraction']}); "
            f"{len(plan.get('practice', [])) - len(bad)} of {len(plan.get('practice', []))} practice runs valid"
            + (f" (invalid: {', '.join(p['name'] for p in bad)})" if bad else "") + ".")


def levels_force_table(rows, laws, levels):
    """The human's peak force per level and law (mean over trials), beside the applied disturbance's and the arm's
    co-contracted stiffness: the practised subject stays below the controller's 60 N bound."""
    lines = ["", "The human's peak force in the plane over a trial [N] (mean over trials; the applied disturbance's peak "
             "beside), and the practised arm's stiffness along x / y [N/m]:", "",
             "| level | " + " | ".join(f"{LAW_NAMES[l]}: human / disturbance" for l in laws) + " | arm K_h |",
             "|---|" + "---|" * (len(laws) + 1)]
    for L in levels:
        K = next((r["human_K_N_m"] for r in rows if r["level"] == L and r.get("human_K_N_m") and not r.get("unpractised")), [None] * 2)
        lines.append(f"| {L} | " + " | ".join(f"{stats.num(mean(rows, l, 'f_h_peak_N', L), '.1f')} / "
                                               f"{stats.num(mean(rows, l, 'd_peak_N', L), '.1f')}" for l in laws)
                     + " | " + " / ".join(stats.num(k, ".0f") if k is not None else "-" for k in K) + " |")
    return lines


def unpractised_lines(rows):
    """What the unpractised operator of eq. 2 (human.practised = false) does at the top level (its runs are no sample)."""
    runs = [r for r in rows if r.get("unpractised")]
    if not runs:
        return []
    return ["", f"The unpractised operator (human.practised = false: eq. 2 with the arm's own K_h ~ 300 N/m, no internal "
            f"model) at L{runs[0]['level']}, one trial per law, not in any statistic:", ""] + [
        f"- {LAW_NAMES[r['law']]}: " + (f"peak human force {r['f_h_peak_N']:.1f} N, " if "f_h_peak_N" in r else "")
        + ("valid" if r["valid"] else f"invalid: {r['invalid_reason']}") for r in runs]


def mean_std(rows, law, key, L=None):
    v = values(rows, law, key, L)
    return (float(np.mean(v)), float(np.std(v))) if v else (float("nan"), float("nan"))


def job_metrics(job, repetitive, configs):
    """One run's row of metrics.json and its series for the figures (None for a run that left no logs)."""
    head = {k: job[k] for k in ("name", "law", "subject", "trial", "level")}
    if job.get("unpractised"):
        head["unpractised"] = True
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
        if s is not None and row["valid"] and not job.get("unpractised"):
            series.setdefault((job["level"], job["law"]), s)  # the first valid run of each, for the figures
    strict_json.write(out / "metrics.json", rows)
    invalid = [r for r in rows if not r["valid"]]
    error = ERROR_KEY.get(plan["experiment"], "E")
    recorded = [r for r in rows if not r.get("unpractised")]
    invalid = [r for r in recorded if not r["valid"]]
    distinct = len({(r.get("E"), r.get("J")) for r in recorded if r["valid"]})
    lines = [f"# Paper 2, {plan['experiment']}: simulated subjects on the simulated Panda", "",
             f"Base scene {pathlib.Path(plan['base_scene']).name}; {len(plan['subjects'])} subjects x {plan['trials']} trials; "
             f"laws: {', '.join(LAW_NAMES[l] for l in laws)}; controller configs "
             f"configs/paper2/{CONFIG_SET[plan['experiment']]}_<law>.toml (paper 2's parameters for this experiment: the "
             f"table in firmware/laws/guided_laws.h). " + practice_text(plan) + " "
             f"E = int ||e|| dt (eq. 29) and J = int |f_h' v| dt ({'eq. 27' if rep else 'eq. 25'}) over the task window "
             f"({'the last iteration' if rep else 'the pass'}: from the target's first to its last moving step) in the task "
             f"plane (x, y: paper 2's n = 2); E_3d / J_3d: the same window in 3-D. The E claims are judged on "
             f"{'E_path, ' if error == 'E_path' else 'E, '}{ERROR_WORDS[error]}: "
             + ("the subjects traced \"a reference shape previously traced by the robot\" and paper 2 speaks of a \"path "
                "error\"; E against the moving target is beside. " if error == "E_path" else
                "the H-MAN's subjects tracked \"the target displayed on the GUI\". ")
             + "E_r is eq. 13's e = x - x_r, beside: only the learning laws track eq. 5's x_r, which under control off and "
             "the velocity-based law drifts with the force the human holds against the environment, so there it measures "
             "the admittance model, not the task (guided_metrics). P_E, P_F (eqs. 30-31): ratio of the means over trials. "
             "Verdicts take one sample per subject (a subject's trials are repeated measures, which differ by the trial's "
             "timing), or the trials of a single subject. Mean +- std over the valid runs: "
             f"{len(recorded) - len(invalid)} of {len(recorded)} valid, {distinct} distinct.", ""]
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
                pe[law].append(guided_metrics.improvement_percent(values(rows, "off", error, L), values(rows, law, error, L)))
                pf[law].append(guided_metrics.improvement_percent(values(rows, "off", "J", L), values(rows, law, "J", L)))
            c = [stats.num(v, ".1f") for v in (pe[laws[1]][-1][0], pe[learn][-1][0], pf[laws[1]][-1][0], pf[learn][-1][0],
                                                pe[learn][-1][1], pe[learn][-1][2], pf[learn][-1][1], pf[learn][-1][2])]
            lines.append(f"| {L} | {c[0]} | {c[1]} | {c[2]} | {c[3]} | {c[4]} +- {c[5]} / {c[6]} +- {c[7]} |")
        fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
        color = dict(zip(laws, ("tab:red", "tab:blue", "tab:green")))  # paper 2's Fig. 4-5 colours
        for law in laws[1:]:
            ax[0, 0].plot(levels, [p[0] for p in pe[law]], "o-", color=color[law], label=LAW_NAMES[law])
            ax[0, 1].plot(levels, [p[0] for p in pf[law]], "o-", color=color[law], label=LAW_NAMES[law])
        for law in laws:  # the three conditions' own E and J, mean +- std over the trials
            for j, key in enumerate((error, "J")):
                m = [mean_std(rows, law, key, L) for L in levels]
                ax[1, j].errorbar(levels, [v[0] for v in m], [v[1] for v in m], marker="o", capsize=3, color=color[law],
                                  label=LAW_NAMES[law])
        ax[0, 0].set_ylabel("P_E [%] (eq. 30)")
        ax[0, 1].set_ylabel("P_F [%] (eq. 31)")
        ax[1, 0].set_ylabel("E [m s] (eq. 29)")
        ax[1, 1].set_ylabel("J [J] (eq. 25)" if not rep else "J [J] (eq. 27)")
        for x in ax.ravel():
            x.legend(fontsize=8)
        for x in ax[1]:
            x.set_xlabel("level L")
        fig.suptitle("Paper 2, Fig. 6: improvement over control off at each level (top), each condition's E and J (bottom)")
        fig.tight_layout()
        fig.savefig(out / "fig6_levels.png", dpi=110)
        plt.close(fig)
        figs.append("fig6_levels.png")
        lines += levels_force_table(rows, laws, levels) + unpractised_lines(rows)
        if rep:
            lines += ["", "Iterations counted by paper 2's rule with impedance learning (mean over trials): "
                      + ", ".join(f"L{L} {stats.num(mean(rows, learn, 'iterations_counted', L), '.1f')}" for L in levels)
                      + f" of {plan['scene']['human']['iterations']} passes; shortest still spell between passes: "
                      + ", ".join(f"L{L} {stats.num(np.min([min(r['still_run_s']) for r in rows if r['valid'] and r['law'] == learn and r['level'] == L and r['still_run_s']] or [np.nan]), '.2f')} s"
                                  for L in levels)]
    else:
        lines += ["| | " + " | ".join(LAW_NAMES[l] for l in laws) + " |", "|---|" + "---|" * len(laws)]
        for key, label in ERROR_ROWS[error] + (("J", "effort J [J]"), ("E_3d", "E_3d, 3-D [m s]"), ("J_3d", "J_3d, 3-D [J]"),
                                                ("rms_err_mm", "RMS tracking error [mm]"), ("f_h_peak_N", "peak human force [N]"),
                                                ("window_s", "task window [s]")):
            lines.append(f"| {label} | " + " | ".join("%s +- %s" % tuple(map(stats.num, mean_std(rows, l, key))) for l in laws) + " |")
        if rep:
            lines.append(f"| {error} first / last iteration [m s] | " + " | ".join(
                "%s / %s" % (stats.num(mean(rows, l, f"{error}_first")), stats.num(mean(rows, l, f"{error}_last"))) for l in laws) + " |")
        lines.append("| learned-disturbance error (second half) | " + " | ".join(
            ("%s %% +- %s %%" % tuple(stats.num(100 * x, ".0f") for x in mean_std(rows, l, "d_hat_rel_err"))) if l in ("adaptive", "ilc") else "-" for l in laws) + " |")
        for law in laws[1:]:
            pe = guided_metrics.improvement_percent(values(rows, "off", error), values(rows, law, error))
            pf = guided_metrics.improvement_percent(values(rows, "off", "J"), values(rows, law, "J"))
            lines.append(f"| P_E / P_F, {LAW_NAMES[law]} [%] | " + " | ".join(
                ("%s / %s (paired %s +- %s / %s +- %s)" % tuple(stats.num(v, ".1f") for v in (pe[0], pf[0], pe[1], pe[2], pf[1], pf[2]))
                 if l == law else "-")
                for l in laws) + " |")
        lines += ["", f"Per subject (mean over trials): {error} [m s] / J [J]", "", "| subject | " + " | ".join(laws) + " |", "|---|" + "---|" * len(laws)]
        for si in range(1, len(plan["subjects"]) + 1):
            lines.append(f"| {si} | " + " | ".join("%s / %s" % (stats.num(mean(rows, l, error, None, si)), stats.num(mean(rows, l, "J", None, si))) for l in laws) + " |")
    lines += ["", "## Paper 2's claims against our data", ""]
    verdicts = [v.record() for v in paper2_judge.judge(plan["experiment"], rows, laws, plan["levels"])]
    strict_json.write(out / "claims.json", verdicts)
    lines += [registry.render(c) for c in verdicts]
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
    r.add_argument("--practice-trials", type=int, default=PRACTICE_TRIALS,
                   help="practice trials per subject and condition before the recorded ones (0: none; default: %(default)s)")
    r.add_argument("--workers", type=int, default=min(os.cpu_count() or 1, 8), help="runs in parallel (default: the cores, %(default)s)")
    r.add_argument("--configs", help="folder of the controller configs <set>_<law>.toml (default: the install's configs/paper2; "
                   "the set of levels_nonrep and levels_rep is field_nonrep and field_rep)")
    al = sub.add_parser("all", help="every experiment on one pool of runs (out/<experiment>/; make experiments)")
    al.add_argument("--out", required=True, help="the folder of the experiments' folders")
    al.add_argument("--rrd", action="store_true", help="a rerun recording per run too (1-3 s and 8-30 MB each; "
                    "varimp-view --log ... --save makes one from a run's logs later)")
    al.add_argument("--trials", type=int, default=5, help="trials per subject (default: %(default)s)")
    al.add_argument("--seed", type=int, default=1, help="seed of the subjects (default: %(default)s)")
    al.add_argument("--practice-trials", type=int, default=PRACTICE_TRIALS,
                    help="practice trials per subject and condition before the recorded ones (0: none; default: %(default)s)")
    al.add_argument("--workers", type=int, default=min(os.cpu_count() or 1, 8), help="runs in parallel (default: the cores, %(default)s)")
    al.add_argument("--configs", help="folder of the controller configs <set>_<law>.toml (default: the install's configs/paper2)")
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
        if not (1 <= a.subjects <= 50 and 1 <= a.trials <= 50 and 1 <= a.workers <= 8 and 0 <= a.practice_trials <= 50):
            r.error("--subjects and --trials in [1, 50], --practice-trials in [0, 50], --workers in [1, 8]")
        return cmd_run(a)
    if a.cmd == "all":
        if not (1 <= a.trials <= 50 and 1 <= a.workers <= 8 and 0 <= a.practice_trials <= 50):
            al.error("--trials in [1, 50], --practice-trials in [0, 50], --workers in [1, 8]")
        return cmd_all(a)
    if a.cmd == "sweep":
        if not (a.scheduler in ("local", "serial") or a.scheduler.startswith("tcp://")) or not 1 <= a.workers <= 64:
            w.error("--scheduler local, serial or tcp://HOST:PORT; --workers in [1, 64]")
        return sweep.cmd_sweep(a)
    return cmd_report(a)


if __name__ == "__main__":
    sys.exit(main())
