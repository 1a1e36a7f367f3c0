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
of its own with TTL 0, nothing leaves the host), computes the run's metrics from its logs (varimp_tools.guided_experiment)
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
import time
import tomllib

import tomli_w

from varimp_tools import guided_experiment as ge
from varimp_tools import locations, strict_json
from varimp_tools.logged_run import RunFailed, bus_uri, run_logged
from varimp_tools.progress import Progress
from varimp_tools.run_log import LogError

SLOT0 = 1000  # run i is on bus slot SLOT0 + i (logged_run.bus_uri): apart from the pools' and the stance study's


class GridError(ValueError):
    pass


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


def plan(grid, out):
    """Every run of the grid as a job (what guided_experiment.metrics reads, plus port and config)."""
    if grid.get("experiment") not in ge.EXPERIMENTS:
        raise GridError(f"experiment must be one of {', '.join(ge.EXPERIMENTS)}, got {grid.get('experiment')!r}")
    base_scene, laws, repetitive, levels = ge.EXPERIMENTS[grid["experiment"]]
    laws = as_list(grid.get("laws", list(laws)))
    bad = [l for l in laws if l not in ge.LAW_NAMES]
    if bad:
        raise GridError(f"laws: unknown {bad} (known: {', '.join(ge.LAW_NAMES)})")
    scenes = [pathlib.Path(s) for s in as_list(grid.get("scenes", [str(locations.data("scenes") / base_scene)]))]
    n_subjects, n_trials = int(grid.get("subjects", 1)), int(grid.get("trials", 1))
    if not (1 <= n_subjects <= 50 and 1 <= n_trials <= 50):
        raise GridError("subjects and trials must be in [1, 50]")
    levels = as_list(grid.get("levels", list(levels) if levels else [None]))
    runs = out / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    jobs, configs = [], {}
    for scene_path, seed, level, scene_keys, params in itertools.product(
            scenes, as_list(grid.get("seeds", [1])), levels, points(grid.get("scene", {})), points(grid.get("params", {}))):
        resolved_scene = ge.resolved("varimp_plant", "--scene", scene_path)
        for si, sub in enumerate(ge.subjects(n_subjects, int(seed))):
            for trial in range(n_trials):
                s = ge.subject_scene(resolved_scene, sub, 1000 * si + trial + 1, level)
                for k, v in scene_keys.items():
                    dotted_set(s, k, v)
                for law in laws:
                    i = len(jobs)
                    name = f"r{i:04d}_{law}"
                    (runs / f"{name}.scene.toml").write_text(tomli_w.dumps(s))
                    key = (law, json.dumps(params, sort_keys=True))
                    if key not in configs:  # one controller config per law and parameter point
                        base = ge.config_path(locations.data("configs") / "paper2", grid["experiment"], law)
                        if not base.exists():
                            raise GridError(f"laws: {law} has no config for experiment {grid['experiment']} ({base})")
                        c = tomllib.loads(base.read_text())
                        for k, v in params.items():
                            dotted_set(c, k, v)
                        path = runs / f"config_{len(configs):03d}_{law}.toml"
                        path.write_text(tomli_w.dumps(c))
                        configs[key] = (str(path), ge.resolved("varimp_ctrl", "--config", path))
                    config, cfg = configs[key]
                    jobs.append({"name": name, "law": law, "subject": si + 1, "trial": trial + 1, "level": level, "seed": seed,
                                 "scene_base": str(scene_path), "scene_keys": scene_keys, "params": params,
                                 "K_h_N_m": sub["K_h_N_m"], "passes": s["human"]["iterations"], "scene": str(runs / f"{name}.scene.toml"),
                                 "config": config, "cfg": cfg, "repetitive": repetitive, "slot": SLOT0 + i,
                                 "log": {k: str(runs / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}})
    return jobs


def execute(job):
    """One run on a worker: the closed loop, then the metrics from its logs. Raises on failure (Dask then
    retries it). Each attempt is counted in runs/NAME.attempts."""
    with open(pathlib.Path(job["log"]["telemetry"]).with_name(f"{job['name']}.attempts"), "a") as f:
        f.write(f"{time.time():.3f}\n")
    can_uri = bus_uri(job.get("bus", "shm"), job["slot"], ttl=0)  # TTL 0: this host only
    plant, ctrl = run_logged(can_uri, job["scene"], job["config"], job["log"])
    row, _ = ge.metrics({**job, "plant": plant, "ctrl": ctrl}, job["repetitive"], job["cfg"])
    return {**summary(job), **row}


def summary(job):
    return {k: job[k] for k in ("name", "law", "subject", "trial", "level", "seed", "scene_base", "scene_keys", "params",
                                "log")}


def failed(job, error):
    return {**summary(job), "valid": False, "failed": True, "invalid_reason": f"run failed twice: {error}"}


def run_serial(jobs, bar):
    rows = []
    for job in jobs:
        for attempt in (1, 2):
            try:
                rows.append(execute(job))
                break
            except (RunFailed, LogError, OSError) as e:
                if attempt == 2:
                    rows.append(failed(job, e))
        bar.step()
    return rows


def run_dask(jobs, scheduler, workers, bar):
    from dask.distributed import Client, LocalCluster, as_completed
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0") \
        if scheduler == "local" else None
    with Client(cluster if cluster else scheduler) as client:
        print(f"sweep: {len(jobs)} runs on {scheduler} ({len(client.scheduler_info()['workers'])} workers), "
              f"dashboard {client.dashboard_link}", flush=True)
        futures = {client.submit(execute, job, retries=1, pure=False, key=f"varimp-{job['name']}"): job for job in jobs}
        rows = {}
        for fut in as_completed(futures):
            job = futures[fut]
            try:
                rows[job["name"]] = fut.result()
            except Exception as e:  # after its retry: reported with the reason, never dropped
                rows[job["name"]] = failed(job, f"{type(e).__name__}: {e}")
            bar.step()
    if cluster:
        cluster.close()
    return [rows[j["name"]] for j in jobs]


def cmd_sweep(a):
    out = pathlib.Path(a.out)
    try:
        grid = tomllib.loads(pathlib.Path(a.grid).read_text())
        jobs = [{**j, "bus": a.bus} for j in plan(grid, out)]
    except (OSError, tomllib.TOMLDecodeError, GridError) as e:
        ge.fail(f"{a.grid}: {e}")
    t0 = time.monotonic()
    bar = Progress(len(jobs), "run", "sweep")
    with bar:
        rows = run_serial(jobs, bar) if a.scheduler == "serial" else run_dask(jobs, a.scheduler, a.workers, bar)
    wall = time.monotonic() - t0
    strict_json.write(out / "sweep.json", {"grid": grid, "scheduler": a.scheduler, "workers": a.workers,
                                            "wall_s": wall, "rows": rows})
    bad = [r for r in rows if r.get("failed")]
    invalid = [r for r in rows if not r.get("valid") and not r.get("failed")]
    print(f"sweep: {len(rows)} runs in {wall:.0f} s, {len(bad)} failed, {len(invalid)} invalid; results in {out / 'sweep.json'}")
    for r in bad + invalid:
        print(f"  {r['name']}: {r['invalid_reason']}")
    return 1 if bad else 0
