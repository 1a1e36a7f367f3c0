"""Paper 2's experiments (Sections V-VI) on the simulated Panda: simulated subjects guide the robot
(the plant's operator model, eq. 2) through virtual fields, carving and grinding, under control off, the
velocity-based law (eq. 24) and impedance learning (eqs. 11-12 non-repetitive, 20-21 repetitive).
Every run is logged to LCM log files (telemetry and ground truth, file:// URLs) and every number and
figure comes from the logs.

    python -m varimp_tools.guided_experiment run    --experiment field_nonrep --out out/field_nonrep
    python -m varimp_tools.guided_experiment report --out out/field_nonrep

`run` talks udp_multicast CAN: run it inside tests/run_isolated.sh --netns (make experiments does).
Experiments: field_nonrep, field_rep, levels_nonrep, levels_rep, carving, grinding. Subjects differ in
arm stiffness and viscosity and in their pace; trials in their pass-to-pass timing (seeded).
Metrics: total error E = int |x - x_h| dt (eq. 29), effort J = int |f_h' v| dt (eq. 25; eq. 27: the
last iteration of repetitive tasks), P_E and P_F against control off (eqs. 30-31), and the learned
against the applied disturbance."""
import argparse
import json
import os
import pathlib
import queue
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from varimp_tools.logged_run import RunFailed, run_logged

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("VARIMP_BIN_DIR", ROOT / "build" / "bin"))
SCENES = ROOT / "sim_plant" / "scenes"
CONFIGS = ROOT / "firmware" / "app" / "configs"
EXPERIMENTS = {
    # name: (scene, laws, repetitive, levels)
    "field_nonrep": ("field_linear.toml", ("off", "velocity", "adaptive"), False, None),
    "field_rep": ("field_periodic.toml", ("off", "velocity", "ilc"), True, None),
    "levels_nonrep": ("field_linear.toml", ("off", "velocity", "adaptive"), False, (1, 2, 3, 4, 5)),
    "levels_rep": ("field_periodic.toml", ("off", "velocity", "ilc"), True, (1, 2, 3, 4, 5)),
    "carving": ("carving.toml", ("off", "velocity", "adaptive"), False, None),
    "grinding": ("grinding.toml", ("off", "velocity", "ilc"), True, None),
}
# paper 2's end-of-iteration rule as the controller applies it (varimp_ctrl's [guided] defaults)
ITERATION_SPEED_M_S, ITERATION_STILL_S = 0.01, 0.5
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


def scene_text(base, subject, trial_seed, level):
    """The base scene resolved by the plant, with the subject's arm and pace and the trial's seed."""
    p = subprocess.run([str(BIN / "varimp_plant"), "--scene", str(base), "--check"], capture_output=True, text=True)
    if p.returncode != 0:
        fail(p.stderr.strip())
    s = tomllib.loads(p.stdout)
    if s["human"]["source"] != "model":
        fail(f"{base}: human.source must be \"model\" (the simulated subject)")
    lines, table = [], None
    period = s["human"]["period_s"] * subject["pace"]
    duration = s["human"]["start_s"] + s["human"]["iterations"] * (period * 1.25 + s["human"]["pause_s"]) + 1.0
    repl = {("human", "K_h_N_m"): subject["K_h_N_m"], ("human", "K_hv_Ns_m"): subject["K_hv_Ns_m"],
            ("human", "period_s"): period, ("human", "seed"): trial_seed, ("scene", "duration_s"): duration}
    if level is not None:
        repl[("field", "level")] = level
    for line in p.stdout.splitlines():
        if line.startswith("["):
            table = line.strip()[1:-1]
        elif "=" in line:
            key = line.split("=")[0].strip()
            if (table, key) in repl:
                v = repl[(table, key)]
                line = f"{key} = {v if isinstance(v, int) else repr(float(v))}"
        lines.append(line)
    return "\n".join(lines) + "\n"


def run_one(job, port):
    try:
        run_logged(f"udpmc:239.74.163.2:{port}", job["scene"], job["config"], job["log"])
    except RunFailed as e:
        fail(f"{job['name']}: {e}")


def cmd_run(a):
    if a.experiment not in EXPERIMENTS:
        fail(f"--experiment must be one of {', '.join(EXPERIMENTS)}")
    base, laws, repetitive, levels = EXPERIMENTS[a.experiment]
    base = pathlib.Path(a.scene) if a.scene else SCENES / base
    out = pathlib.Path(a.out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    subs = subjects(a.subjects, a.seed)
    jobs = []
    for level in levels or (None,):
        for si, sub in enumerate(subs):
            for trial in range(a.trials):
                text = scene_text(base, sub, 1000 * si + trial + 1, level)
                for law in laws:
                    name = f"{'' if level is None else f'L{level}_'}s{si + 1}_t{trial + 1}_{law}"
                    scene = out / "runs" / f"{name}.scene.toml"
                    scene.write_text(text)
                    jobs.append({"name": name, "law": law, "subject": si + 1, "trial": trial + 1, "level": level,
                                 "scene": str(scene), "config": str(CONFIGS / f"paper2_{law}.toml"),
                                 "log": {k: str(out / "runs" / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}})
    t0 = time.monotonic()
    done = [0]
    ports = queue.Queue()  # one bus per worker: two runs never share a multicast port
    for w in range(a.workers):
        ports.put(43113 + w)

    def work(job):
        port = ports.get()
        try:
            run_one(job, port)
        finally:
            ports.put(port)
        done[0] += 1
        n = len(jobs)
        bar = "#" * (30 * done[0] // n)
        print(f"\r[{bar:30s}] {done[0]}/{n} runs, {time.monotonic() - t0:.0f} s", end="", flush=True)

    with ThreadPoolExecutor(max_workers=a.workers) as pool:
        list(pool.map(work, jobs))
    print()
    plan = {"experiment": a.experiment, "repetitive": repetitive, "laws": list(laws), "levels": list(levels or []),
            "subjects": subs, "trials": a.trials, "base_scene": str(base), "jobs": jobs, "wall_s": time.monotonic() - t0}
    (out / "plan.json").write_text(json.dumps(plan, indent=2))


# ---- analysis (from the logs) ----

def read_run(job):
    import lcm
    sys.path.insert(0, str(ROOT / "build" / "gen" / "lcm" / "python"))
    from varimp import ground_truth_t, telemetry_t
    tm = [telemetry_t.decode(e.data) for e in lcm.EventLog(job["log"]["telemetry"], "r")]
    gt = [ground_truth_t.decode(e.data) for e in lcm.EventLog(job["log"]["ground_truth"], "r")]
    if not tm or not gt:
        fail(f"{job['name']}: empty log")
    by = {g.step: g for g in gt}
    rows = [(m, by[m.plant_step]) for m in tm if m.plant_step in by]
    return rows


def metrics(job, repetitive):
    rows = read_run(job)
    t = np.array([g.sim_time_s for _, g in rows])
    dt = 1e-3
    active = np.array([g.human_pass >= 0 for _, g in rows])
    passes = np.array([g.human_pass for _, g in rows])
    err = np.array([np.linalg.norm(np.subtract(g.O_p_TCP_m, g.O_p_human_target_m)) for _, g in rows])
    power = np.array([abs(np.dot(g.O_W_human[:3], g.O_v_TCP[:3])) for _, g in rows])
    d = np.array([g.O_W_disturbance[:3] if np.any(g.O_W_disturbance[:3]) else g.O_W_contact[:3] for _, g in rows])
    d_hat = np.array([m.O_d_hat_N for m, _ in rows])
    n_pass = int(passes.max()) if len(passes) else 0
    last = passes == (n_pass - 1 if repetitive else 0)
    f_h = np.array([g.O_W_human[:3] for _, g in rows])
    v = np.array([g.O_v_TCP[:3] for _, g in rows])
    sel = last if repetitive else active
    fn, vn = np.linalg.norm(f_h[sel], axis=1), np.linalg.norm(v[sel], axis=1)
    ok = (fn > 1e-9) & (vn > 1e-9)
    res = {"E": float(np.sum(err[active]) * dt), "J": float(np.sum(power[sel]) * dt),
           "f_h_mean_N": float(np.mean(fn)), "speed_mean_m_s": float(np.mean(vn)),
           "cos_f_v_mean": float(np.mean(np.abs(np.sum(f_h[sel][ok] * v[sel][ok], axis=1)) / (fn[ok] * vn[ok]))) if np.any(ok) else 0.0,
           "rms_err_mm": float(1e3 * np.sqrt(np.mean(err[active] ** 2))), "iterations_counted": int(rows[-1][0].iteration),
           "duration_s": float(t[-1])}
    if repetitive:
        res["E_first"] = float(np.sum(err[passes == 0]) * dt)
        res["E_last"] = float(np.sum(err[passes == n_pass - 1]) * dt)
        res["pass_s"] = [float(np.sum(passes == k) * dt) for k in range(n_pass)]
        res["E_pass"] = [float(np.sum(err[passes == k]) * dt) for k in range(n_pass)]
        slow = np.linalg.norm(v, axis=1) < ITERATION_SPEED_M_S
        res["still_run_s"] = [longest_run(slow[passes == k]) * dt for k in range(n_pass)]
    res.update(work_budget(f_h[sel], v[sel], d[sel], np.array([m.O_u_N for m, _ in rows])[sel], d_hat[sel], dt))
    half = active & (t > t[active][0] + 0.5 * (t[active][-1] - t[active][0]))
    if job["law"] in ("adaptive", "ilc") and np.sum(d[half] ** 2) > 0:
        res["d_hat_rel_err"] = float(np.sqrt(np.sum((d_hat[half, :2] - d[half, :2]) ** 2) / np.sum(d[half, :2] ** 2)))
        x = np.array([np.subtract(g.O_p_TCP_m, g.O_p_task_origin_m) for _, g in rows])
        res["d_fit_rel_err"] = eq6_fit_residual(x[half, :2], v[half, :2], d[half, :2])
        res["d_hat_lag_s"] = lag_s(d[half, :2], d_hat[half, :2], dt)
    return res, (t, err, d[:, :2], d_hat[:, :2], passes)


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


def work_table(stat, laws, levels, explain):
    """The report's work budget per law (and level, if there are levels), then effort_why's sentences if asked."""
    lvl = levels != [None]
    keys = ("J", "W_h_drive_J", "W_h_brake_J", "W_env_J", "W_law_J", "W_dhat_J")
    lines = ["", "## Why, from the data: work on the arm's motion [J] (mean over trials)", "",
             "| " + ("level | " if lvl else "") + "law | J | human drives | human brakes | environment | law's u | of it -d^ |",
             "|---" * (7 + lvl) + "|"]
    for L in levels:
        for law in laws:
            lines.append("| " + (f"{L} | " if lvl else "") + f"{LAW_NAMES[law]} | "
                         + " | ".join(f"{stat(law, k, L)[0]:+.3f}" for k in keys) + " |")
    return lines + ([""] + effort_why(lambda law, key, L=None: stat(law, key, L), laws, levels) if explain else [])


def effort_why(stat, laws, levels):
    """Sentences that read the effort claim off the work budget, per level where learning loses to another law."""
    learn, out = laws[-1], []
    for L in levels:
        J = {law: stat(law, "J", L)[0] for law in laws}
        lower = [law for law in laws[:-1] if J[law] <= J[learn]]
        if not lower:
            continue
        at = f"at level {L}" if L is not None else "here"
        for other in lower:
            env, drive = stat(other, "W_env_J", L)[0], stat(other, "W_h_drive_J", L)[0]
            out.append(
                f"- why J is not lowest {at} ({LAW_NAMES[other]} {J[other]:.3f} J vs learning {J[learn]:.3f} J): under "
                f"{LAW_NAMES[other]} the environment does {env:+.3f} J of work on the motion"
                + (" (it pushes the arm along: eq. 6's +K_v x' is negative damping, and a spring centred on the "
                   "target circle does no work along it)" if env > 0 else "")
                + f" and its law {stat(other, 'W_law_J', L)[0]:+.3f} J, so the human drives only {drive:.3f} J and brakes "
                f"{stat(other, 'W_h_brake_J', L)[0]:.3f} J; with learning the law does {stat(learn, 'W_law_J', L)[0]:+.3f} J "
                f"(of it the learned -d^ {stat(learn, 'W_dhat_J', L)[0]:+.3f} J, the assistive -K_e e' "
                f"{stat(learn, 'W_law_J', L)[0] - stat(learn, 'W_dhat_J', L)[0]:+.3f} J; cancelling the environment "
                f"would take {-stat(learn, 'W_env_J', L)[0]:+.3f} J) and the environment {stat(learn, 'W_env_J', L)[0]:+.3f} J, "
                f"and the human drives {stat(learn, 'W_h_drive_J', L)[0]:.3f} J and brakes {stat(learn, 'W_h_brake_J', L)[0]:.3f} J. "
                f"J = int |f_h' v| dt counts braking as effort: learning's extra "
                f"{J[learn] - J[other]:.3f} J is braking ({stat(learn, 'W_h_brake_J', L)[0] - stat(other, 'W_h_brake_J', L)[0]:+.3f} J) "
                f"and driving ({stat(learn, 'W_h_drive_J', L)[0] - drive:+.3f} J): the human holds back an arm the learned "
                f"compensation pushes along its motion"
                + (f" (d^ lags d by {stat(learn, 'd_hat_lag_s', L)[0]:.2f} s: a late estimate of a force that turns with "
                   "the hand has a component along the motion)" if stat(learn, 'd_hat_lag_s', L)[0] > 0 else ""))
    return out


def cmd_report(a):
    out = pathlib.Path(a.out)
    if not (out / "plan.json").exists():
        fail(f"{out / 'plan.json'}: no runs yet (guided_experiment run)")
    plan = json.loads((out / "plan.json").read_text())
    rep, laws = plan["repetitive"], plan["laws"]
    learn = laws[-1]
    rows, series = [], {}
    for job in plan["jobs"]:
        m, s = metrics(job, rep)
        rows.append({**{k: job[k] for k in ("law", "subject", "trial", "level")}, **m})
        series.setdefault((job["level"], job["law"]), s)  # the first subject's first trial, for the figures
    (out / "metrics.json").write_text(json.dumps(rows, indent=2))

    def stat(law, key, level=None, subject=None):
        v = [r[key] for r in rows if r["law"] == law and r["level"] == level and key in r and (subject is None or r["subject"] == subject)]
        return (float(np.mean(v)), float(np.std(v))) if v else (float("nan"), float("nan"))

    lines = [f"# Paper 2, {plan['experiment']}: simulated subjects on the simulated Panda", "",
             f"Base scene {pathlib.Path(plan['base_scene']).name}; {len(plan['subjects'])} subjects x {plan['trials']} trials; "
             f"laws: {', '.join(LAW_NAMES[l] for l in laws)}. E = int |x - x_h| dt (eq. 29), J = int |f_h' v| dt "
             f"({'eq. 27, last iteration' if rep else 'eq. 25'}). Mean +- std over all subjects and trials.", ""]
    levels = plan["levels"] or [None]
    figs = []
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if plan["levels"]:
        lines += ["| level | P_E velocity [%] | P_E learning [%] | P_F velocity [%] | P_F learning [%] |", "|---|---|---|---|---|"]
        pe, pf = {l: [] for l in laws[1:]}, {l: [] for l in laws[1:]}
        for L in levels:
            E_N, J_N = stat("off", "E", L)[0], stat("off", "J", L)[0]
            for law in laws[1:]:
                pe[law].append(100 * (E_N - stat(law, "E", L)[0]) / E_N)
                pf[law].append(100 * (J_N - stat(law, "J", L)[0]) / J_N)
            lines.append(f"| {L} | {pe[laws[1]][-1]:.1f} | {pe[learn][-1]:.1f} | {pf[laws[1]][-1]:.1f} | {pf[learn][-1]:.1f} |")
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for law in laws[1:]:
            ax[0].plot(levels, pe[law], "o-", label=LAW_NAMES[law])
            ax[1].plot(levels, pf[law], "o-", label=LAW_NAMES[law])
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
        lines += ["", "## Paper 2's claims against our data", ""]
        better_J = all(pf[learn][i] > pf[laws[1]][i] and pf[learn][i] > 0 for i in range(len(levels)))
        better_E = all(pe[learn][i] > pe[laws[1]][i] and pe[learn][i] > 0 for i, L in enumerate(levels) if L >= 3)
        lines.append(f"- {'holds' if better_J else 'does NOT hold'}: impedance learning has lower effort J than velocity-based "
                     f"and control off at every level (P_F learning {', '.join(f'{v:.0f}' for v in pf[learn])} % vs velocity "
                     f"{', '.join(f'{v:.0f}' for v in pf[laws[1]])} %)")
        lines.append(f"- {'holds' if better_E else 'does NOT hold'}: lower total error E at L >= 3 (P_E learning "
                     f"{', '.join(f'{v:.0f}' for v in pe[learn])} % vs velocity {', '.join(f'{v:.0f}' for v in pe[laws[1]])} %)")
        if rep:
            counted = [stat(learn, "iterations_counted", L)[0] for L in levels]
            still = [np.mean([min(r["still_run_s"][:-1] or [0.0]) for r in rows if r["law"] == learn and r["level"] == L]) for L in levels]
            n_pass = len(next(r for r in rows if r["law"] == learn)["pass_s"])
            lines.append(f"- iterations counted by paper 2's rule with impedance learning (mean over trials, of {n_pass} passes): "
                         + ", ".join(f"L{L} {c:.1f}" for L, c in zip(levels, counted))
                         + f"; shortest still spell between passes (speed below {ITERATION_SPEED_M_S} m/s): "
                         + ", ".join(f"L{L} {x:.2f} s" for L, x in zip(levels, still))
                         + f". The rule needs {ITERATION_STILL_S} s: where the field keeps the held arm moving between passes, "
                         "the passes run together as one iteration and eq. 21 learns along its one long path")
        lines += work_table(stat, laws, levels, explain=not better_J)
    else:
        lines += ["| | " + " | ".join(LAW_NAMES[l] for l in laws) + " |", "|---|" + "---|" * len(laws)]
        for key, label in (("E", "total error E [m s]"), ("J", "effort J [J]"), ("rms_err_mm", "RMS tracking error [mm]")):
            lines.append(f"| {label} | " + " | ".join("%.4f +- %.4f" % stat(l, key) for l in laws) + " |")
        if rep:
            lines.append("| E first / last iteration [m s] | " + " | ".join(
                "%.4f / %.4f" % (stat(l, "E_first")[0], stat(l, "E_last")[0]) for l in laws) + " |")
        lines.append("| learned-disturbance error (second half) | " + " | ".join(
            ("%.0f %% +- %.0f %%" % tuple(100 * np.array(stat(l, "d_hat_rel_err")))) if l in ("adaptive", "ilc") else "-" for l in laws) + " |")
        lines += ["", "Per subject (mean over trials): E [m s] / J [J]", "", "| subject | " + " | ".join(laws) + " |", "|---|" + "---|" * len(laws)]
        for si in range(1, len(plan["subjects"]) + 1):
            lines.append(f"| {si} | " + " | ".join("%.4f / %.4f" % (stat(l, "E", None, si)[0], stat(l, "J", None, si)[0]) for l in laws) + " |")
        lines += ["", "## Paper 2's claims against our data", ""]
        E = {l: stat(l, "E")[0] for l in laws}
        J = {l: stat(l, "J")[0] for l in laws}
        lines.append(f"- {'holds' if E[learn] < min(E[l] for l in laws[:-1]) else 'does NOT hold'}: impedance learning has the lowest "
                     f"total error E ({', '.join(f'{LAW_NAMES[l]} {E[l]:.4f}' for l in laws)})")
        j_holds = J[learn] < min(J[l] for l in laws[:-1])
        lines.append(f"- {'holds' if j_holds else 'does NOT hold'}: impedance learning needs the "
                     f"least effort J ({', '.join(f'{LAW_NAMES[l]} {J[l]:.4f}' for l in laws)})")
        if rep:
            ok = stat(learn, "E_last")[0] < stat(learn, "E_first")[0]
            lens = [r["pass_s"] for r in rows if r["law"] == learn][0]
            lines.append(f"- {'holds' if ok else 'does NOT hold'}: the last iteration's error is below the first's with impedance "
                         f"learning ({stat(learn, 'E_first')[0]:.4f} -> {stat(learn, 'E_last')[0]:.4f} m s; iterations of "
                         f"{', '.join(f'{x:.2f}' for x in lens)} s in the first trial; E per iteration "
                         + ", ".join(f"{np.mean([r['E_pass'][k] for r in rows if r['law'] == learn and len(r['E_pass']) > k]):.4f}"
                                     for k in range(len(lens))) + " m s, mean over trials)")
        if "d_hat_rel_err" in next((r for r in rows if r["law"] == learn), {}):
            lines.append(f"- learned against actual disturbance: relative error {100 * stat(learn, 'd_hat_rel_err')[0]:.0f} % "
                         f"+- {100 * stat(learn, 'd_hat_rel_err')[1]:.0f} % over the second half of each trial; the best constant "
                         f"eq. 6 model fitted to the applied disturbance over the same window leaves "
                         f"{100 * stat(learn, 'd_fit_rel_err')[0]:.0f} % (what no constant K, K_v, k_p can learn: "
                         f"{'position-periodic field, learned per place by the ILC' if rep and plan['experiment'].startswith('field') else 'contact friction changing sign with the motion, tool vibration, roughness' if plan['experiment'] in ('carving', 'grinding') else 'none: the field is eq. 6'}); "
                         f"d^ lags d by {stat(learn, 'd_hat_lag_s')[0]:.2f} s")
        lines += work_table(stat, laws, [None], explain=not j_holds)
        fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        for law in laws:
            t, err, d, d_hat, _ = series[(None, law)]
            ax[0].plot(t, 1e3 * err, label=LAW_NAMES[law])
        t, err, d, d_hat, _ = series[(None, learn)]
        ax[1].plot(t, d[:, 0], "k-", lw=1, label="applied d_x")
        ax[1].plot(t, d_hat[:, 0], "r-", lw=1, label="learned d_x")
        ax[1].plot(t, d[:, 1], "k--", lw=1, label="applied d_y")
        ax[1].plot(t, d_hat[:, 1], "r--", lw=1, label="learned d_y")
        ax[0].set_ylabel("|x - x_h| [mm]")
        ax[1].set_ylabel("disturbance [N]")
        ax[1].set_xlabel("time [s]")
        ax[0].legend(fontsize=8)
        ax[1].legend(fontsize=8, ncol=2)
        fig.suptitle(f"Paper 2 ({plan['experiment']}): tracking error, and learned vs applied disturbance (subject 1, trial 1)")
        fig.tight_layout()
        fig.savefig(out / "fig_error_disturbance.png", dpi=110)
        plt.close(fig)
        fig, ax = plt.subplots(figsize=(8, 4))
        x = np.arange(1, len(plan["subjects"]) + 1)
        for i, law in enumerate(laws):
            ax.bar(x + 0.25 * (i - 1), [stat(law, "E", None, s)[0] for s in x], 0.25, label=LAW_NAMES[law])
        ax.set_xlabel("subject")
        ax.set_ylabel("E [m s]")
        ax.legend(fontsize=8)
        ax.set_title("Paper 2, Figs. 7 / 11: total error per subject")
        fig.tight_layout()
        fig.savefig(out / "fig_subjects.png", dpi=110)
        plt.close(fig)
        figs += ["fig_error_disturbance.png", "fig_subjects.png"]
    lines += ["", "Figures: " + ", ".join(figs) + f". Logs: runs/*.lcmlog ({len(plan['jobs'])} runs, {plan['wall_s']:.0f} s).", ""]
    (out / "report.md").write_text("\n".join(lines))
    print("\n".join(l for l in lines if l.startswith("|") or l.startswith("- ")))
    print(f"guided_experiment: report in {out / 'report.md'}")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run an experiment (inside a network namespace) and log every run")
    r.add_argument("--experiment", required=True, help=", ".join(EXPERIMENTS))
    r.add_argument("--scene", help="base scene instead of the experiment's (any field, carving or grinding scene)")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--subjects", type=int, default=6, help="simulated subjects (default: %(default)s)")
    r.add_argument("--trials", type=int, default=5, help="trials per subject (default: %(default)s)")
    r.add_argument("--seed", type=int, default=1, help="seed of the subjects (default: %(default)s)")
    r.add_argument("--workers", type=int, default=2, help="runs in parallel (default: %(default)s)")
    p = sub.add_parser("report", help="tables and figures from the logs")
    p.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    if a.cmd == "run":
        if not (1 <= a.subjects <= 50 and 1 <= a.trials <= 50 and 1 <= a.workers <= 8):
            fail("--subjects and --trials in [1, 50], --workers in [1, 8]")
        cmd_run(a)
        return 0
    return cmd_report(a)


if __name__ == "__main__":
    sys.exit(main())
