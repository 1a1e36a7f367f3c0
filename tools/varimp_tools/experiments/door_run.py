"""Paper 1's door runs, run and checked: each DoorRun a closed loop over the given CAN link (logged_run), its
validity decided from its logs (door_analysis.validity) as it ends, and a rerun recording beside them if asked."""

import pathlib
import time
import tomllib

from varimp_tools import run_validity, view
from varimp_tools.experiments.door_analysis import validity
from varimp_tools.experiments.door_plan import write_plan
from varimp_tools.logged_run import RunFailed, run_logged
from varimp_tools.progress import Progress


def run_one(plan, run, can_uri, o):
    """One run; a program that fails makes the run invalid, it does not stop the others."""
    t0 = time.monotonic()
    try:
        run.plant, run.ctrl = run_logged(
            can_uri,
            run.scene,
            run.config,
            run.log,
            ("--duration-s", repr(o.duration_s)),
            auth_key=o.auth_key,
            engine=o.engine,
        )
    except RunFailed as e:
        run.run_error = str(e)
    run.wall_s = time.monotonic() - t0
    v = validity(plan, run)
    run.valid, run.invalid_reason = v["valid"], v["invalid_reason"]
    if o.rrd and not run.run_error:  # a rerun recording beside the logs (varimp-view; rerun OUT.rrd opens it)
        run.rrd = str(pathlib.Path(o.out) / f"{run.name}.rrd")
        view.record(list(run.log.values()), run.rrd, tomllib.loads(pathlib.Path(run.scene).read_text()))


def run_all(plan, can_uri, o, quiet=False):
    """Every run of the plan one after the other on can_uri, plan.json rewritten with what came of them. quiet: no
    progress bar and no line per run (stance_study runs many plans at once)."""
    bar = None if quiet else Progress(len(plan["runs"]), "run", "door runs")
    for name, run in plan["runs"].items():
        run_one(plan, run, can_uri, o)
        if bar:
            print(
                f"door_experiment: {name} (case {run.case}): {run.wall_s:.1f} s, "
                + ("valid" if run.valid else f"INVALID: {run.invalid_reason}")
                + f", logs {run.log['telemetry']}, {run.log['ground_truth']}",
                flush=True,
            )
            bar.step()
    if bar:
        bar.close()
    write_plan(o.out, plan)


def invalid_exit(plan, allow):
    return run_validity.exit_code("door_experiment", [(n, r.record()) for n, r in plan["runs"].items()], allow)
