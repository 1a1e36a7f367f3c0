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
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from varimp_tools import add_version, strict_json, sweep
from varimp_tools.experiments import guided_figures, guided_report
from varimp_tools.experiments.guided_analysis import job_metrics
from varimp_tools.experiments.guided_plan import ALL_SUBJECTS, EXPERIMENTS, PRACTICE_TRIALS, PlanError, plan
from varimp_tools.experiments.guided_run import execute, finish, invalid_exit
from varimp_tools.experiments.paper2_claims import ERROR_KEY
from varimp_tools.logged_run import AUTH_KEY_HELP, BUSES, ENGINE_HELP, ENGINES


def fail(msg):
    print(f"guided_experiment: {msg}", file=sys.stderr)
    sys.exit(1)


def cmd_run(a):
    """One experiment: plan, practice, the recorded runs, plan.json."""
    t0 = time.monotonic()
    jobs, rounds, meta = plan(a.experiment, a.out, a.subjects, a.trials, a.seed, a.scene, a.configs, a.practice_trials)
    meta["engine"] = a.engine
    execute(jobs, rounds, a.workers, a.rrd, a.experiment, a.bus, a.auth_key, a.engine)
    print(
        f"guided_experiment: {len(jobs)} runs after {sum(map(len, rounds))} practice runs in "
        f"{time.monotonic() - t0:.0f} s",
        flush=True,
    )
    finish(a.out, meta, jobs, rounds, time.monotonic() - t0)
    return invalid_exit([j.record() for j in jobs], a.allow_invalid)


def cmd_all(a):
    """Every experiment's runs on one pool (out/<experiment>/ each, as `run` writes it)."""
    t0 = time.monotonic()
    planned = {
        e: plan(
            e,
            pathlib.Path(a.out) / e,
            ALL_SUBJECTS.get(e, 6),
            a.trials,
            a.seed,
            configs_path=a.configs,
            practice_trials=a.practice_trials,
        )
        for e in EXPERIMENTS
    }
    jobs = [j for js, _, _ in planned.values() for j in js]
    rounds = [[j for _, rs, _ in planned.values() if len(rs) > k for j in rs[k]] for k in range(a.practice_trials)]
    for _, _, meta in planned.values():
        meta["engine"] = a.engine
    execute(jobs, rounds, a.workers, a.rrd, "all", a.bus, a.auth_key, a.engine)
    wall_s = time.monotonic() - t0
    for e, (js, rs, meta) in planned.items():
        finish(pathlib.Path(a.out) / e, meta, js, rs, wall_s)
        bad = sum(not j.valid for j in js if not j.unpractised)
        print(
            f"guided_experiment: {e}: {len(js)} runs, {bad} invalid, after {sum(map(len, rs))} practice runs",
            flush=True,
        )
    print(
        f"guided_experiment: {len(jobs)} runs of {len(planned)} experiments after {sum(map(len, rounds))} practice "
        f"runs "
        f"in {wall_s:.0f} s",
        flush=True,
    )
    return invalid_exit([j.record() for j in jobs], a.allow_invalid)


def measure(plan_, workers):
    """Every run's row of metrics.json (one process a core: reading the logs is the cost), and the first valid run's
    series of each level and law for the figures."""
    n = len(plan_["jobs"])
    with ProcessPoolExecutor(max_workers=workers) as pool:
        done = list(pool.map(job_metrics, plan_["jobs"], [plan_["repetitive"]] * n, [plan_["configs"]] * n))
    rows, series = [], {}
    for job, (row, s) in zip(plan_["jobs"], done):
        rows.append(row)
        if s is not None and row["valid"] and not job.get("unpractised"):
            series.setdefault((job["level"], job["law"]), s)
    return rows, series


def cmd_report(a):
    """metrics.json, claims.json, the figures and report.md from the logs of a run folder."""
    out = pathlib.Path(a.out)
    if not (out / "plan.json").exists():
        fail(f"{out / 'plan.json'}: no runs yet (guided_experiment run)")
    plan_ = json.loads((out / "plan.json").read_text())
    rows, series = measure(plan_, a.workers)
    strict_json.write(out / "metrics.json", rows)
    lines, verdicts = guided_report.report(plan_, rows)
    strict_json.write(out / "claims.json", verdicts)
    figs = guided_figures.figures(out, plan_, rows, series, ERROR_KEY.get(plan_["experiment"], "E"))
    lines += [
        "",
        "Figures: " + ", ".join(figs) + f". Logs: runs/*.lcmlog ({len(plan_['jobs'])} runs, {plan_['wall_s']:.0f} s).",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
    print("\n".join(l for l in lines if l.startswith("|") or l.startswith("- ")))
    print(f"guided_experiment: report in {out / 'report.md'}")
    return invalid_exit(rows, a.allow_invalid)


def parser():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run an experiment and log every run")
    r.add_argument("--experiment", required=True, choices=list(EXPERIMENTS), help="the experiment")
    r.add_argument("--scene", help="base scene instead of the experiment's (any field, carving or grinding scene)")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument(
        "--no-rrd",
        dest="rrd",
        action="store_false",
        help="no rerun recording per run (default: runs/RUN.rrd beside its logs, about 1 s and 8-30 MB each)",
    )
    r.add_argument("--subjects", type=int, default=6, help="simulated subjects (default: %(default)s)")
    r.add_argument(
        "--configs",
        help="folder of the controller configs <set>_<law>.toml (default: the install's configs/paper2; "
        "the set of levels_nonrep and levels_rep is field_nonrep and field_rep)",
    )
    al = sub.add_parser("all", help="every experiment on one pool of runs (out/<experiment>/; make experiments)")
    al.add_argument("--out", required=True, help="the folder of the experiments' folders")
    al.add_argument(
        "--rrd",
        action="store_true",
        help="a rerun recording per run too (1-3 s and 8-30 MB each; "
        "varimp-view --log ... --save makes one from a run's logs later)",
    )
    al.add_argument(
        "--configs", help="folder of the controller configs <set>_<law>.toml (default: the install's configs/paper2)"
    )
    for x in (r, al):
        x.add_argument("--trials", type=int, default=5, help="trials per subject (default: %(default)s)")
        x.add_argument("--seed", type=int, default=1, help="seed of the subjects (default: %(default)s)")
        x.add_argument(
            "--practice-trials",
            type=int,
            default=PRACTICE_TRIALS,
            help="practice trials per subject and condition before the recorded ones (0: none; default: %(default)s)",
        )
        x.add_argument(
            "--workers",
            type=int,
            default=min(os.cpu_count() or 1, 8),
            help="runs in parallel (default: the cores, %(default)s)",
        )
        x.add_argument("--auth-key", metavar="FILE", help=AUTH_KEY_HELP)
        x.add_argument("--engine", choices=ENGINES, default="ode", help=ENGINE_HELP)
    w = sub.add_parser(
        "sweep",
        help="a grid of runs on Dask distributed (varimp_tools.sweep)",
        description=sweep.__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    w.add_argument("--grid", required=True, metavar="GRID.toml", help="the grid (see varimp_tools.sweep)")
    w.add_argument("--out", required=True, help="output folder, shared by the workers")
    w.add_argument("--scheduler", default="local", help="local (a LocalCluster here), tcp://HOST:PORT, or serial")
    w.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="local workers (default: cores, %(default)s)"
    )
    p = sub.add_parser("report", help="tables and figures from the logs")
    p.add_argument("--out", required=True)
    p.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="processes reading the logs (default: %(default)s)"
    )
    for x in (r, al, w):
        x.add_argument(
            "--bus",
            choices=BUSES,
            default="shm",
            help="the CAN link between each run's plant and controller: shm (shared memory, no network; default) "
            "or udpmc (udp_multicast: run inside a network namespace); lock-step runs give the same logs on either",
        )
    for x in (r, al, p):
        x.add_argument(
            "--allow-invalid",
            action="store_true",
            help="exit 0 even when runs are invalid (they are still excluded and listed)",
        )
    return ap


def out_of_range(a):
    """What is wrong with the arguments' ranges, or None."""
    if a.cmd in ("run", "all") and not (
        1 <= a.trials <= 50
        and 1 <= a.workers <= 8
        and 0 <= a.practice_trials <= 50
        and 1 <= getattr(a, "subjects", 1) <= 50
    ):
        return "--subjects and --trials in [1, 50], --practice-trials in [0, 50], --workers in [1, 8]"
    if a.cmd == "sweep" and (
        not (a.scheduler in ("local", "serial") or a.scheduler.startswith("tcp://")) or not 1 <= a.workers <= 64
    ):
        return "--scheduler local, serial or tcp://HOST:PORT; --workers in [1, 64]"
    return None


def main(argv=None):
    ap = parser()
    a = ap.parse_args(argv)
    if out_of_range(a):
        ap.error(out_of_range(a))
    try:
        return {"run": cmd_run, "all": cmd_all, "sweep": sweep.cmd_sweep, "report": cmd_report}[a.cmd](a)
    except PlanError as e:
        fail(str(e))


if __name__ == "__main__":
    sys.exit(main())
