"""Paper 1's door experiment (Section III): the three impedance cases on the same door, whose hinge sits
off its nominal place, plus the external-intervention run; each run logged to an LCM log file, every
number and figure made from the logs.

    python -m varimp_tools.door_experiment run    --scene sim_plant/scenes/door.toml --out out/door --can URI
    python -m varimp_tools.door_experiment report --out out/door

`run` talks CAN: on vcan0 it runs inside tests/run_isolated.sh (User-Mode Linux where the kernel has no
CAN), as `make demo` does; udp_multicast needs a network namespace. Telemetry and ground truth go
straight into LCM log files (file:// URLs), so nothing is lost when the CPU is busy. The controller is told only the
nominal door (hinge
where the start TCP's handle would put it, the scene's radius); the scene's hinge offset is the
uncertainty. The demonstrations are synthesised for that nominal door and the GMM trained on them
(varimp_tools.teach). Case 2's scale and Case 3's constant CDS follow paper 1's rules: the scale keeps the
mean stiffness-ellipse area in the x-y plane along the planned path equal to Case 1's, and Case 3 uses
Case 1's CDS at the start."""

import argparse
import dataclasses
import json
import pathlib
import sys

from varimp_tools import add_version, demonstrations, locations, strict_json
from varimp_tools.experiments import door_figures, door_report
from varimp_tools.experiments.door_analysis import measure, validity
from varimp_tools.experiments.door_plan import (
    INTERVENTION_AT,
    INTERVENTION_N,
    INTERVENTION_S,
    OPEN_S,
    RUNS,
    DoorError,
    DoorOptions,
    default_intervention,
    prepare,
    run_from_record,
)
from varimp_tools.experiments.door_run import invalid_exit, run_all
from varimp_tools.logged_run import AUTH_KEY_HELP, ENGINE_HELP, ENGINES
from varimp_tools.run_log import LogError


def fail(msg):
    print(f"door_experiment: {msg}", file=sys.stderr)
    sys.exit(1)


def cmd_run(a):
    """Plan (train the model, write the configs and scenes), run the four runs, plan.json."""
    o = DoorOptions(**{f.name: getattr(a, f.name) for f in dataclasses.fields(DoorOptions)})
    plan = prepare(o)
    run_all(plan, a.can, o)
    return invalid_exit(plan, a.allow_invalid)


def cmd_report(a):
    """metrics.json, claims.json, the figures and report.md from the logs of a run folder."""
    out = pathlib.Path(a.out)
    if not (out / "plan.json").exists():
        fail(f"{out / 'plan.json'}: no runs yet (door_experiment run)")
    plan = json.loads((out / "plan.json").read_text())
    plan["runs"] = {n: run_from_record(n, r) for n, r in plan["runs"].items()}
    for name, run in plan["runs"].items():
        if run.valid is None:
            v = validity(plan, run)
            run.valid, run.invalid_reason = v["valid"], v["invalid_reason"]
        if run.run_error:
            fail(f"{name}: {run.invalid_reason} (no logs to report)")
    data, m, counts = measure(plan)
    figs = door_figures.figures(plan, data, out)
    lines, verdicts = door_report.report(plan, m, counts, figs)
    (out / "report.md").write_text("\n".join(lines))
    strict_json.write(out / "metrics.json", m)
    strict_json.write(out / "claims.json", verdicts)
    print("\n".join(door_report.console_table(m)))
    print(f"door_experiment: report in {out / 'report.md'}, figures in {out}/")
    return invalid_exit(plan, a.allow_invalid)


def parser():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run the four door runs (inside an isolated network) and log them")
    r.add_argument(
        "--scene", default=str(locations.data("scenes") / "door.toml"), help="door scene (default: %(default)s)"
    )
    r.add_argument("--out", default="out/door", help="output folder (default: %(default)s)")
    r.add_argument("--can", default="socketcan:vcan0", help="CAN link URI (default: %(default)s)")
    r.add_argument("--model", help="GMR model file (default: train one for the nominal door)")
    r.add_argument(
        "--no-rrd",
        dest="rrd",
        action="store_false",
        help="no rerun recording per run (default: OUT/RUN.rrd beside the logs, about 1 s and 8 MB each)",
    )
    r.add_argument("--auth-key", metavar="FILE", help=AUTH_KEY_HELP)
    r.add_argument("--engine", choices=ENGINES, default="ode", help=ENGINE_HELP)
    demonstrations.add_person_arguments(r)
    r.add_argument("--runs", default=",".join(RUNS), help="runs to make, of %(default)s (default: all)")
    r.add_argument(
        "--hinge",
        choices=("nominal", "estimate"),
        default="nominal",
        help="the planner's circle: nominal (paper 1: the mismatch with the real door is what the cases' "
        "impedances absorb) or estimate (fitted to the hand's path: opens any door of the envelope to its "
        "target) (default: %(default)s)",
    )
    r.add_argument("--opening-deg", type=float, default=60.0, help="target opening [deg] (default: %(default)s)")
    r.add_argument("--open-s", type=float, default=OPEN_S, help="planned opening time [s] (paper 1: %(default)s)")
    r.add_argument(
        "--law",
        choices=("eq25", "eq24"),
        default="eq25",
        help="the impedance law: eq25 (paper 1's, v_d = 0) or eq24 (with the planner's v_d and the feedforward "
        "Lambda a_d + mu v_d) (default: %(default)s)",
    )
    r.add_argument("--r", type=float, default=1e-6, help="LQR control weight (paper 1: %(default)s)")
    r.add_argument("--duration-s", type=float, help="simulated time per run [s] (default: the opening + 6 s)")
    r.add_argument(
        "--intervention",
        type=float,
        nargs=3,
        metavar=("N", "FROM_S", "TO_S"),
        help="the intervention run's force at the handle against the opening [N] and its window [s] "
        f"(default: {INTERVENTION_N:g} N from {100 * INTERVENTION_AT:.0f} %% of the opening for "
        f"{INTERVENTION_S:g} s: {' '.join(map(str, default_intervention(OPEN_S)))} with --open-s {OPEN_S:g})",
    )
    p = sub.add_parser("report", help="figures and report.md from the logs")
    p.add_argument("--out", default="out/door", help="folder of the runs (default: %(default)s)")
    for x in (r, p):
        x.add_argument(
            "--allow-invalid", action="store_true", help="exit 0 even when runs are invalid (they are still listed)"
        )
    return ap


def out_of_range(a):
    """What is wrong with the run's options, or None."""
    if not 5.0 <= a.opening_deg <= 130.0:
        return f"--opening-deg must be in [5, 130], got {a.opening_deg}"
    if not 0.5 <= a.open_s <= 120.0:
        return f"--open-s must be in [0.5, 120] s, got {a.open_s}"
    if demonstrations.person_arguments_error(a):
        return demonstrations.person_arguments_error(a)
    if not set(a.runs) <= set(RUNS) or not {"case1", "case2", "case3"} <= set(a.runs):
        return f"--runs: case1, case2 and case3 and optionally intervention, got {','.join(a.runs)}"
    return None


def main(argv=None):
    ap = parser()
    a = ap.parse_args(argv)
    if a.cmd == "run":
        a.runs = tuple(a.runs.split(","))
        if out_of_range(a):
            ap.error(out_of_range(a))
    try:
        return cmd_run(a) if a.cmd == "run" else cmd_report(a)
    except (DoorError, LogError) as e:
        fail(str(e))


if __name__ == "__main__":
    sys.exit(main())
