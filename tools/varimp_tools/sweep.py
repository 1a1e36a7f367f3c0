"""Sweeps of paper 2's guided experiments on Dask distributed: any product of subjects, trials, field
levels, seeds, scenes, scene keys and controller parameters, one lock-step run per point.

    varimp-experiment sweep --grid GRID.toml --out OUT [--scheduler local | tcp://HOST:8786 | serial]

GRID.toml (every key optional but experiment; a list sweeps, a single value is set in every run):

    experiment = "field_nonrep"              # the base experiment: its scene and laws
    laws = ["off", "adaptive"]               # default: the experiment's laws
    subjects = 2                             # simulated subjects per seed (arm impedance and pace drawn)
    trials = 1                               # trials per subject (trial seed 1000 * subject + trial)
    levels = [1, 3]                          # field levels (default: the scene's)
    seeds = [1, 2]                           # subject-draw seeds
    scenes = ["sim_plant/scenes/field_linear.toml"]   # base scenes (default: the experiment's)
    [scene]                                  # scene keys, dotted: a value or a list of values
    "human.iterations" = 1
    [params]                                 # controller config keys, dotted: a value or a list
    "guided.adaptive_A_f" = [500.0, 1000.0]            # a per-axis key takes one number for every axis

The client plans every run (its scene and controller config written under OUT/runs/, which must be a
directory the workers share) and submits them; a worker runs the plant and the controller in lock-step
on a bus of their own (--bus shm, the default: shared memory, no network; --bus udpmc: a udp_multicast port
of its own with TTL 0, nothing leaves the host), computes the run's metrics from its logs
(varimp_tools.experiments.guided_analysis)
and returns the metrics and the log paths only. A run that fails is retried once by Dask and then reported
as failed, not lost. Results: OUT/sweep.json (one row per run), progress on stderr (tqdm), the Dask
dashboard's address printed. With --bus udpmc the runs send multicast on the worker's loopback: run the
workers inside a network namespace (tests/run_isolated.sh --netns) or on nodes where that is allowed.

--scheduler local (default) starts a LocalCluster of --workers processes here; tcp://HOST:8786 uses a
running scheduler (every worker needs the same varimp install and the shared OUT); serial runs the same
function in this process, one run after the other (the reference a sweep is checked against)."""

import itertools
import json
import pathlib
import sys
import time
import tomllib
from dataclasses import dataclass

from varimp_tools import config_keys, locations, strict_json
from varimp_tools.experiments import guided_plan as gp
from varimp_tools.experiments.guided_analysis import metrics
from varimp_tools.logged_run import RunFailed, bus_uri, run_logged
from varimp_tools.progress import Progress
from varimp_tools.run_log import LogError

SLOT0 = 1000  # run i is on bus slot SLOT0 + i (logged_run.bus_uri): apart from the pools' and the stance study's


class GridError(ValueError):
    pass


@dataclass
class SweepRun:
    """One grid point's run: the experiment's Job (its grid point in job.point) and what a worker needs besides."""

    job: gp.Job
    cfg: dict  # the controller config as varimp_ctrl resolved it
    repetitive: bool
    slot: int  # its bus slot
    bus: str = "shm"


def as_list(v):
    return v if isinstance(v, list) else [v]


def dotted_set(d, key, value):
    *path, last = key.split(".")
    for p in path:
        d = d.setdefault(p, {})
    d[last] = value


def points(table):
    """The product of a {dotted key: value or list} table, as a list of {key: value}."""
    keys = sorted(table)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(as_list(table[k]) for k in keys))] or [{}]


def grid_axes(grid):
    """The grid's experiment, laws, base scenes, subjects, trials and levels, checked."""
    if grid.get("experiment") not in gp.EXPERIMENTS:
        raise GridError(f"experiment must be one of {', '.join(gp.EXPERIMENTS)}, got {grid.get('experiment')!r}")
    base_scene, laws, repetitive, levels = gp.EXPERIMENTS[grid["experiment"]]
    laws = as_list(grid.get("laws", list(laws)))
    bad = [l for l in laws if l not in gp.LAW_NAMES]
    if bad:
        raise GridError(f"laws: unknown {bad} (known: {', '.join(gp.LAW_NAMES)})")
    scenes = [pathlib.Path(s) for s in as_list(grid.get("scenes", [str(locations.data("scenes") / base_scene)]))]
    n_subjects, n_trials = int(grid.get("subjects", 1)), int(grid.get("trials", 1))
    if not (1 <= n_subjects <= 50 and 1 <= n_trials <= 50):
        raise GridError("subjects and trials must be in [1, 50]")
    return (
        laws,
        scenes,
        n_subjects,
        n_trials,
        as_list(grid.get("levels", list(levels) if levels else [None])),
        repetitive,
    )


def law_config(configs, runs, experiment, law, params):
    """The controller config of a law at a parameter point (written once per law and point): (path, resolved)."""
    key = (law, json.dumps(params, sort_keys=True))
    if key not in configs:
        base = gp.config_path(locations.data("configs") / "paper2", experiment, law)
        if not base.exists():
            raise GridError(f"laws: {law} has no config for experiment {experiment} ({base})")
        c = tomllib.loads(base.read_text())
        for k, v in params.items():
            dotted_set(c, k, v)
        path = runs / f"config_{len(configs):03d}_{law}.toml"
        config_keys.write("ctrl_config", path, c)
        configs[key] = (str(path), gp.resolved("varimp_ctrl", "--config", path))
    return configs[key]


def plan(grid, out):
    """Every run of the grid as a SweepRun: the experiment's planner (guided_plan) at each point of the grid."""
    laws, scenes, n_subjects, n_trials, levels, repetitive = grid_axes(grid)
    runs = pathlib.Path(out) / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    planned, configs = [], {}
    for scene_path, seed, level, scene_keys, params in itertools.product(
        scenes, as_list(grid.get("seeds", [1])), levels, points(grid.get("scene", {})), points(grid.get("params", {}))
    ):
        resolved_scene = gp.resolved("varimp_plant", "--scene", scene_path)
        for si, sub in enumerate(gp.subjects(n_subjects, int(seed))):
            for trial in range(n_trials):
                s = gp.subject_scene(resolved_scene, sub, 1000 * si + trial + 1, level)
                for k, v in scene_keys.items():
                    dotted_set(s, k, v)
                for law in laws:
                    config, cfg = law_config(configs, runs, grid["experiment"], law, params)
                    point = {"seed": seed, "scene_base": str(scene_path), "scene_keys": scene_keys, "params": params}
                    job = gp.job_at(
                        runs,
                        f"r{len(planned):04d}_{law}",
                        s,
                        law=law,
                        subject=si + 1,
                        trial=trial + 1,
                        level=level,
                        K_h_N_m=sub["K_h_N_m"],
                        config=config,
                        point=point,
                    )
                    planned.append(SweepRun(job, cfg, repetitive, SLOT0 + len(planned)))
    return planned


def execute(run):
    """One run on a worker: the closed loop, then the metrics from its logs. Raises on failure (Dask then
    retries it). Each attempt is counted in runs/NAME.attempts."""
    job = run.job
    with open(pathlib.Path(job.log["telemetry"]).with_name(f"{job.name}.attempts"), "a") as f:
        f.write(f"{time.time():.3f}\n")
    job.plant, job.ctrl = run_logged(
        bus_uri(run.bus, run.slot, ttl=0), job.scene, job.config, job.log
    )  # TTL 0: this host
    row, _ = metrics(job, run.repetitive, run.cfg)
    return {**summary(run), **row}


def summary(run):
    j = run.job
    return {
        "name": j.name,
        "law": j.law,
        "subject": j.subject,
        "trial": j.trial,
        "level": j.level,
        **j.point,
        "log": j.log,
    }


def failed(run, error):
    return {**summary(run), "valid": False, "failed": True, "invalid_reason": f"run failed twice: {error}"}


def run_serial(runs, bar):
    rows = []
    for run in runs:
        for attempt in (1, 2):
            try:
                rows.append(execute(run))
                break
            except (RunFailed, LogError, OSError) as e:
                if attempt == 2:
                    rows.append(failed(run, e))
        bar.step()
    return rows


def run_dask(runs, scheduler, workers, bar):
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = (
        LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
        if scheduler == "local"
        else None
    )
    with Client(cluster if cluster else scheduler) as client:
        print(
            f"sweep: {len(runs)} runs on {scheduler} ({len(client.scheduler_info()['workers'])} workers), "
            f"dashboard {client.dashboard_link}",
            flush=True,
        )
        futures = {
            client.submit(execute, run, retries=1, pure=False, key=f"varimp-{run.job.name}"): run for run in runs
        }
        rows = {}
        for fut in as_completed(futures):
            run = futures[fut]
            try:
                rows[run.job.name] = fut.result()
            except Exception as e:  # after its retry: reported with the reason, never dropped
                rows[run.job.name] = failed(run, f"{type(e).__name__}: {e}")
            bar.step()
    if cluster:
        cluster.close()
    return [rows[r.job.name] for r in runs]


def cmd_sweep(a):
    out = pathlib.Path(a.out)
    try:
        grid = tomllib.loads(pathlib.Path(a.grid).read_text())
        runs = plan(grid, out)
    except (OSError, tomllib.TOMLDecodeError, GridError, gp.PlanError) as e:
        print(f"guided_experiment: {a.grid}: {e}", file=sys.stderr)
        return 1
    for r in runs:
        r.bus = a.bus
    t0 = time.monotonic()
    bar = Progress(len(runs), "run", "sweep")
    with bar:
        rows = run_serial(runs, bar) if a.scheduler == "serial" else run_dask(runs, a.scheduler, a.workers, bar)
    wall = time.monotonic() - t0
    strict_json.write(
        out / "sweep.json", {"grid": grid, "scheduler": a.scheduler, "workers": a.workers, "wall_s": wall, "rows": rows}
    )
    bad = [r for r in rows if r.get("failed")]
    invalid = [r for r in rows if not r.get("valid") and not r.get("failed")]
    print(
        f"sweep: {len(rows)} runs in {wall:.0f} s, {len(bad)} failed, {len(invalid)} invalid; results in "
        f"{out / 'sweep.json'}"
    )
    for r in bad + invalid:
        print(f"  {r['name']}: {r['invalid_reason']}")
    return 1 if bad else 0
