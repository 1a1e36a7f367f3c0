"""Teaching in one command: demonstrations (synthesised, or read from CSV files) -> CDS -> GMM (K sweep)
-> the model file the controller loads -> the figures of paper 1, Fig. 3.

    python -m varimp_tools.teach --out out/teach                 default synthesised door demonstrations
    python -m varimp_tools.teach --demos DIR --out out/teach     your motion capture (DIR/*.csv)

Writes into --out: demos/*.csv (synthesised only), model.gmr, k_sweep.csv, k_sweep.png,
fig3_demonstrations.png, fig3_reproduction.png, teach.json (summary). Every file is written atomically;
on bad input nothing is written and the message names the file, line and column.
"""

import argparse
import math
import pathlib
import sys
import time

import numpy as np

from . import add_version, arm_stiffness, atomic, demonstrations, gmr_model, plots, strict_json, training


def planned_circle(task, n=200):
    """The robot's planned path: the handle's arc, as the controller will follow it."""
    t = np.linspace(0.0, 1.0, n)
    return demonstrations.handle_path(task, t, 1.0)


def run(args):
    t0 = time.perf_counter()
    out = pathlib.Path(args.out)
    task = demonstrations.DoorTask(
        hinge_xy_m=tuple(args.hinge),
        radius_m=args.door_radius,
        handle_z_m=args.handle_height,
        opening_rad=math.radians(args.opening_deg),
        duration_s=args.duration,
    )
    person = demonstrations.person_from(args)
    source = args.demos or "the synthesised demonstrations"
    if args.demos:
        files = sorted(pathlib.Path(args.demos).glob("*.csv"))
        if not files:
            raise demonstrations.DemoError(f"{args.demos}: no *.csv demonstrations")
        demos = [demonstrations.read_csv(f) for f in files]
    else:
        demos = demonstrations.synthesise(args.n_demos, args.rate_hz, args.seed, task, person)
    X = training.dataset(demos, args.alpha1, args.alpha2)  # may raise TrainingError
    k_max = args.components or args.k_max
    if len(X) < training.min_samples(k_max):
        raise training.TrainingError(
            f"{source}: {len(X)} samples in {len(demos)} demonstrations, but K = {k_max} components "
            f"need at least {training.min_samples(k_max)} (K x (9 + 1))"
        )
    if args.components:
        curve = [(args.components, None, None, None)]
        k = args.components
        gmm = training.fit(X, k, args.seed)
    else:
        curve = training.sweep(X, args.k_max, args.seed, show_progress=not args.quiet)
        k = training.choose_k(curve, args.knee)
        gmm = training.fit(X, k, args.seed)
    model = training.to_model(gmm, X)

    out.mkdir(parents=True, exist_ok=True)
    if not args.demos:
        (out / "demos").mkdir(exist_ok=True)
        for d in demos:
            demonstrations.write_csv(out / "demos" / f"{d.name}.csv", d)
    model_path = out / "model.gmr"
    gmr_model.write(model_path, model)
    if curve[0][1] is not None:
        atomic.write_text(
            out / "k_sweep.csv",
            "K,avg_log_likelihood,iterations,seconds\n"
            + "".join(f"{c[0]},{c[1]!r},{c[2]},{c[3]:.4f}\n" for c in curve),
        )
        plots.sweep_figure(out / "k_sweep.png", curve, k)
    cds_per_demo = [arm_stiffness.cds(d.shoulder, d.elbow, d.hand, args.alpha1, args.alpha2)[0] for d in demos]
    plots.demonstrations_figure(out / "fig3_demonstrations.png", demos, cds_per_demo)
    path = planned_circle(task)
    C = plots.firmware_cds(model_path, path, args.varimp_math)
    plots.reproduction_figure(out / "fig3_reproduction.png", path, C)
    summary = dict(
        demonstrations=len(demos),
        samples=int(len(X)),
        components=int(k),
        model=str(model_path),
        sweep=[dict(K=c[0], avg_log_likelihood=c[1], iterations=c[2], seconds=c[3]) for c in curve],
        seconds=time.perf_counter() - t0,
    )
    strict_json.write(out / "teach.json", summary)
    return summary


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_version(ap)
    ap.add_argument("--out", default="out/teach", help="output folder (default: %(default)s)")
    ap.add_argument("--demos", help="folder of demonstration CSV files (default: synthesise)")
    ap.add_argument("--n-demos", type=int, default=5, help="synthesised demonstrations (default: %(default)s)")
    ap.add_argument("--rate-hz", type=float, default=100.0, help="synthesised sample rate (default: %(default)s)")
    ap.add_argument("--seed", type=int, default=1, help="random seed (default: %(default)s)")
    door = demonstrations.DoorTask()
    ap.add_argument(
        "--hinge",
        type=float,
        nargs=2,
        default=door.hinge_xy_m,
        metavar=("X", "Y"),
        help="door hinge axis in the robot base frame [m] (default: %(default)s)",
    )
    ap.add_argument(
        "--door-radius", type=float, default=door.radius_m, help="hinge to handle [m] (default: %(default)s)"
    )
    ap.add_argument(
        "--handle-height",
        type=float,
        default=door.handle_z_m,
        help="handle z in the robot base frame [m] (default: %(default)s)",
    )
    ap.add_argument(
        "--opening-deg",
        type=float,
        default=math.degrees(door.opening_rad),
        help="opening angle [deg] (default: %(default)s)",
    )
    ap.add_argument("--duration", type=float, default=door.duration_s, help="opening time [s] (default: %(default)s)")
    demonstrations.add_person_arguments(ap)
    ap.add_argument("--alpha1", type=float, default=arm_stiffness.ALPHA1, help="eq. 4 (default: %(default)s)")
    ap.add_argument("--alpha2", type=float, default=arm_stiffness.ALPHA2, help="eq. 4 (default: %(default)s)")
    ap.add_argument("--k-max", type=int, default=10, help="largest K of the sweep (default: %(default)s)")
    ap.add_argument("--components", type=int, help="use this K, no sweep")
    ap.add_argument(
        "--knee",
        type=float,
        default=0.1,
        help="K choice: stop when one more component adds less than this fraction of what the "
        "second added (default: %(default)s)",
    )
    ap.add_argument("--varimp-math", default=str(plots.VARIMP_MATH), help="the firmware's math probe")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    for name, v, lo, hi in (
        ("--n-demos", a.n_demos, 1, 100),
        ("--k-max", a.k_max, 1, 16),
        ("--components", a.components or 1, 1, 16),
    ):
        if not lo <= v <= hi:
            ap.error(f"{name} must be in [{lo}, {hi}], got {v}")
    if not (a.rate_hz > 0 and math.isfinite(a.rate_hz)) or not (0 < a.knee < 1):
        ap.error("--rate-hz must be positive and --knee in (0, 1)")
    for name, v in (("--door-radius", a.door_radius), ("--duration", a.duration), ("--opening-deg", a.opening_deg)):
        if not (v > 0 and math.isfinite(v)):
            ap.error(f"{name} must be a positive number, got {v}")
    if demonstrations.person_arguments_error(a):
        ap.error(demonstrations.person_arguments_error(a))
    try:
        s = run(a)
    except (demonstrations.DemoError, training.TrainingError, arm_stiffness.PostureError) as e:
        print(f"teach: {e}", file=sys.stderr)
        return 1
    print(
        f"teach: {s['demonstrations']} demonstrations, {s['samples']} samples, K = {s['components']}, "
        f"model {s['model']}, {s['seconds']:.1f} s; figures in {a.out}/"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
