"""How much delay and loss the impedance laws stand (make fault-study): paper 1's door (Case 1, at two LQR
weights r, so two translational stiffnesses) and paper 2's non-repetitive field (its control-off and adaptive
conditions) over a grid of loop delay and frame loss, each cell one lock-step run:

    python -m varimp_tools.fault_study run    --out out/faults [--quick]
    python -m varimp_tools.fault_study report --out out/faults

A cell's loss L is the fault model's (faulty:drop=L,...,clock=steps: firmware/io/can_fault.h) on both programs'
links, with seeds of their own; its delay D is the plant's --state-delay-ms (the state the controller sees is D
steps old: exact in lock-step). A lost frame costs a missed step, which the plant's watchdog (3 ms) counts; the
wait for a lost command is cut to 20 ms of wall time (--lockstep-wait-ms) so the grid runs in minutes. Per cell:
whether the run stayed valid (varimp_tools.run_validity), the safety reaction, passivity (the tank's lowest level
for the door; the energy the controller put into the arm, the port's balance, for both), the task's outcome, and
the Colgate-Schenkel passivity bound for the same K, B and sample period with the delayed-damping limit of each
joint (fault_metrics). out/faults/report.md and heatmap.png (fault_report)."""

import argparse
import dataclasses
import pathlib
import sys
import time

from varimp_tools import add_version, fault_metrics, fault_report, strict_json
from varimp_tools.experiments import door_analysis, door_plan, guided_plan, guided_run
from varimp_tools.logged_run import ENGINE_HELP, ENGINES, RunFailed, map_on_buses, run_logged
from varimp_tools.run_log import LogError, read_run

DELAYS_MS = (0.0, 1.0, 2.0, 3.0, 5.0, 10.0)
LOSSES = (0.0, 0.01, 0.05, 0.2)
DOOR_R = (
    1e-6,
    1e-7,
)  # paper 1's r, and a stiffer (K ~2.7 x; at 1e-8 the case's K_c passes 5000 N/m, the config's bound)
FIELD_LAWS = ("off", "adaptive")
QUICK = {"delays": (0.0, 10.0), "losses": (0.0, 0.2), "door_r": (1e-6,), "laws": ("off",)}
# a lost frame is a wait that runs out (lock-step): 20 ms of wall time, so that the grid runs in minutes; the VM
# stalls a process 5-50 ms at times, so a cell may see a miss more than its losses (cells.json counts both)
PLANT_ARGS = ("--lockstep-wait-ms", "20")
DT_S = 1e-3


@dataclasses.dataclass
class Cell:
    """One run of the grid and what came of it."""

    study: str  # door or field
    variant: str  # door: r; field: the law
    delay_ms: float
    loss: float
    name: str
    scene: str
    config: str
    log: dict
    plant: dict = None
    ctrl: dict = None
    run_error: str = ""
    valid: bool = None
    invalid_reason: str = None
    metrics: dict = dataclasses.field(default_factory=dict)
    duration_s: float = None  # simulated time (None: the scene's)
    seed: int = 1  # the plant's fault model's; the controller's is seed + 1

    def faulty(self, uri, side):
        """The cell's fault model around the run's bus (side 0: the plant's link, 1: the controller's)."""
        if self.loss <= 0.0:
            return uri
        return f"faulty:drop={self.loss:g},seed={self.seed + side},clock=steps:{uri}"


def door_cells(out, grid):
    """The door's plans (one per r, the demonstrator's model trained once) and their cells."""
    cells, plans, model = [], {}, None
    for r in grid["door_r"]:
        o = door_plan.DoorOptions(out=str(out / f"door_r{r:g}"), runs=("case1",), r=r, model=model)
        plan = door_plan.prepare(o)
        model = model or str(pathlib.Path(o.out) / "teach" / "model.gmr")  # trained once, for the first r
        plans[f"{r:g}"] = plan
        run = plan["runs"]["case1"]
        for d in grid["delays"]:
            for loss in grid["losses"]:
                name = f"door_r{r:g}_d{d:g}_l{loss:g}"
                log = {k: str(out / "runs" / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}
                cells.append(Cell("door", f"{r:g}", d, loss, name, run.scene, run.config, log, duration_s=o.duration_s))
    return cells, plans


def field_cells(out, grid):
    """field_nonrep's first subject's first trial per law (no practice: the faults are the study), per cell."""
    jobs, _, _ = guided_plan.plan("field_nonrep", out / "field", 1, 1, 1, practice_trials=0)
    cells = []
    for job in (j for j in jobs if j.law in grid["laws"]):
        for d in grid["delays"]:
            for loss in grid["losses"]:
                name = f"field_{job.law}_d{d:g}_l{loss:g}"
                log = {k: str(out / "runs" / f"{name}.{k}.lcmlog") for k in ("telemetry", "ground_truth")}
                cells.append(Cell("field", job.law, d, loss, name, job.scene, job.config, log))
    return cells, {j.law: j for j in jobs}


def run_cell(cell, uri, engine=None):
    plant_args = (*PLANT_ARGS, "--state-delay-ms", repr(cell.delay_ms))
    if cell.duration_s:
        plant_args += ("--duration-s", repr(cell.duration_s))
    try:
        cell.plant, cell.ctrl = run_logged(
            cell.faulty(uri, 0),
            cell.scene,
            cell.config,
            cell.log,
            plant_args,
            ctrl_uri=cell.faulty(uri, 1),
            engine=engine,
        )
    except RunFailed as e:
        cell.run_error = str(e)


def check_cell(cell, plans, jobs):
    """Validity as the experiments decide it, and the cell's metrics (fault_metrics)."""
    if cell.study == "door":
        v = door_analysis.validity(plans[cell.variant], cell)
    else:
        job = dataclasses.replace(jobs[cell.variant], log=cell.log, plant=cell.plant, ctrl=cell.ctrl)
        job.run_error = cell.run_error
        guided_run.check(job)
        v = {"valid": job.valid, "invalid_reason": job.invalid_reason}
    cell.valid, cell.invalid_reason = v["valid"], v["invalid_reason"]
    try:
        cell.metrics = fault_metrics.cell_metrics(cell, read_run(cell.log) if not cell.run_error else None)
    except LogError as e:
        cell.metrics = {"logs": str(e)}


def run(a):
    out = pathlib.Path(a.out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    grid = QUICK if a.quick else {"delays": DELAYS_MS, "losses": LOSSES, "door_r": DOOR_R, "laws": FIELD_LAWS}
    t0 = time.monotonic()
    door, plans = door_cells(out, grid)
    field, jobs = field_cells(out, grid)
    cells = door + field
    for i, c in enumerate(cells):
        c.seed = 1 + 2 * i
    print(f"fault_study: {len(cells)} runs ({len(door)} door, {len(field)} field), {a.workers} at a time", flush=True)

    def work(cell, uri):
        run_cell(cell, uri, a.engine)
        check_cell(cell, plans, jobs)
        verdict = "valid" if cell.valid else f"INVALID: {cell.invalid_reason}"
        print(f"fault_study: {cell.name}: {verdict}", flush=True)

    map_on_buses(work, cells, a.workers, "shm", first_slot=200)
    wall_s = time.monotonic() - t0
    strict_json.write(
        out / "cells.json",
        {
            "grid": {k: list(v) for k, v in grid.items()},
            "engine": a.engine,
            "wall_s": wall_s,
            "door_plans": {r: {k: p[k] for k in ("K_c_N_m", "target_rad", "open_s")} for r, p in plans.items()},
            "cells": [dataclasses.asdict(c) for c in cells],
        },
    )
    print(f"fault_study: {len(cells)} runs in {wall_s:.0f} s; cells in {out / 'cells.json'}")
    return report(a)


def report(a):
    out = pathlib.Path(a.out)
    if not (out / "cells.json").is_file():
        print(f"fault_study: {out / 'cells.json'}: no runs yet (fault_study run)", file=sys.stderr)
        return 1
    fault_report.write(out)
    print(f"fault_study: report in {out / 'report.md'}, figure {out / 'heatmap.png'}")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run the grid, then report")
    r.add_argument("--out", default="out/faults", help="output folder (default: %(default)s)")
    r.add_argument("--quick", action="store_true", help="a 2 x 2 grid of the door at r = 1e-6 and the field off")
    r.add_argument("--workers", type=int, default=2, help="runs at a time (default: %(default)s)")
    r.add_argument("--engine", choices=ENGINES, default="ode", help=ENGINE_HELP)
    p = sub.add_parser("report", help="report.md and heatmap.png from the runs")
    p.add_argument("--out", default="out/faults", help="folder of the runs (default: %(default)s)")
    a = ap.parse_args(argv)
    return run(a) if a.cmd == "run" else report(a)


if __name__ == "__main__":
    sys.exit(main())
