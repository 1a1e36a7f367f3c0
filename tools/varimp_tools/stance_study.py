"""Paper 1 over the demonstrator's stance: where the person stands to pull the door (in front of it, beside
its handle), their body height and elbow swivel shape the CDS (eqs. 1-4), and with it what the three
impedance cases do. For each stance this trains the model from that person's demonstrations, runs Cases 1-3
on the door (varimp_tools.door_experiment), and reports the CDS's x-y axis ratio and major-axis angle
against the panel along the path, and which of paper 1's claims hold.

    python -m varimp_tools.stance_study --out out/stance        (--bus udpmc: inside tests/run_isolated.sh --netns)

Writes out/stance/report.md, stance.json and fig_stance.png; each stance's runs under out/stance/<stance>/.
The default demonstrations (make demo) are one stance of this grid, chosen before any claim was looked at."""

import argparse
import itertools
import json
import math
import pathlib
import sys
import time

import numpy as np

from varimp_tools import add_version, demonstrations, locations, plots, strict_json
from varimp_tools.experiments import stats
from varimp_tools.experiments.door_analysis import measure
from varimp_tools.experiments.door_plan import CASES, DoorError, DoorOptions, prepare
from varimp_tools.experiments.door_report import door_claims
from varimp_tools.experiments.door_run import run_all
from varimp_tools.logged_run import BUSES, ENGINE_HELP, ENGINES, map_on_buses
from varimp_tools.progress import Progress
from varimp_tools.run_log import LogError

GRID = {
    "height_m": (1.60, 1.75, 1.90),
    "front_m": (0.30, 0.45),
    "lateral_m": (0.0, 0.15, 0.30),
    "swivel_deg": (15.0, 45.0),
}
# the door claims that compare the cases, by id, with a short name for the tables
CASE_CLAIMS = {
    "p1.fig4a.case2_more_elongated": "C2 ellipses more elongated",
    "p1.fig4a.case3_more_isotropic": "C3 more isotropic",
    "p1.fig5.free_error_lowest": "free error C1 lowest",
    "p1.fig5.free_input_lowest": "free input C1 lowest",
    "p1.fig5.constrained_first_half_less": "constrained error C2, C3 < C1 (1st half)",
    "p1.fig5.constrained_first_half_input_much_larger": "constrained input C2 much larger (1st half)",
    "p1.fig5.constrained_end_case3_larger": "end input C3 largest",
}
SHORT = list(CASE_CLAIMS.values())


def fail(msg):
    print(f"stance_study: {msg}", file=sys.stderr)
    sys.exit(1)


def stance_name(s):
    return f"H{s['height_m']:.2f}_f{s['front_m']:.2f}_l{s['lateral_m']:.2f}_s{s['swivel_deg']:.0f}"


def door_verdicts(stance, d, can_uri, scene, engine="ode"):
    """Cases 1-3 of the door experiment for one stance, in this process (door_plan, door_run, door_analysis: no
    figures): (plan, metrics, {claim id: verdict record}). metrics.json and claims.json are written under d."""
    o = DoorOptions(
        out=str(d),
        scene=str(scene),
        runs=CASES,
        height=stance["height_m"],
        front=stance["front_m"],
        lateral=stance["lateral_m"],
        swivel_deg=stance["swivel_deg"],
        engine=engine,
    )
    plan = prepare(o)
    run_all(plan, can_uri, o, quiet=True)
    bad = next((r for r in plan["runs"].values() if r.run_error), None)
    if bad:
        raise DoorError(f"{bad.name}: {bad.run_error} (no logs to report)")
    _, m, _ = measure(plan)
    claims = door_claims(m, plan)
    strict_json.write(d / "metrics.json", m)
    strict_json.write(d / "claims.json", claims)
    return plan, m, {c["id"]: c for c in claims}


def run_stance(stance, out, can_uri, scene, engine="ode"):
    """One stance: teach + Cases 1-3 + their claims. Returns its record (or why it could not be run)."""
    try:
        plan, m, claims = door_verdicts(stance, out / stance_name(stance), can_uri, scene, engine)
    except (DoorError, LogError) as e:
        reason = (str(e).strip().splitlines() or ["failed"])[-1]
        if "teach: " in reason:  # the person cannot reach the handle from there: say that, not the command line
            reason = "out of reach: " + reason.split("teach: ", 1)[1].split(": stand closer")[0]
        return {**stance, "ran": False, "reason": reason}
    ratio, angle = np.array(plan["cds_xy_ratio"]), np.array(plan["cds_major_to_panel_deg"])
    return {
        **stance,
        "ran": True,
        "xy_ratio_mean": float(ratio.mean()),
        "xy_ratio_min": float(ratio.min()),
        "xy_ratio_max": float(ratio.max()),
        "angle_start_deg": float(angle[0]),
        "angle_mid_deg": float(angle[len(angle) // 2]),
        "angle_end_deg": float(angle[-1]),
        "verdicts": [claims[cid]["verdict"] for cid in CASE_CLAIMS],
        "e_free_rms_mm": [m[c]["e_free_rms_mm"] for c in CASES],
        "U_constrained_first_half_rms_N": [m[c]["U_constrained_first_half_rms_N"] for c in CASES],
        "U_constrained_end_N": [m[c]["U_constrained_end_N"] for c in CASES],
        "valid": all(m[c]["valid"] for c in CASES),
    }


def figure(rows, out):
    ran = [r for r in rows if r["ran"]]
    fig, ax = plots.plt.subplots(1, len(CASE_CLAIMS), figsize=(3.2 * len(CASE_CLAIMS), 4), sharey=True)
    marks = {
        stats.HOLDS: ("o", "tab:green"),
        stats.FAILS: ("x", "tab:red"),
        stats.NO_DIFF: ("s", "0.6"),
        stats.NOT_MEASURED: ("^", "k"),
    }
    for k, a in enumerate(ax):
        for verdict, (mk, col) in marks.items():
            sel = [r for r in ran if r["verdicts"][k] == verdict]
            if sel:
                a.scatter(
                    [r["xy_ratio_mean"] for r in sel],
                    [r["angle_mid_deg"] for r in sel],
                    marker=mk,
                    color=col,
                    label=verdict,
                )
        a.set_title(SHORT[k], fontsize=9)
        a.set_xlabel("CDS x-y axis ratio (mean along the path)")
    ax[0].set_ylabel("major axis vs panel, mid-opening [deg]")
    ax[0].legend(fontsize=7)
    fig.suptitle("Paper 1's claims over the demonstrator's stance (each point one stance)")
    plots.save(fig, out / "fig_stance.png")


def report(rows, out, default, wall_s):
    ran = [r for r in rows if r["ran"]]
    lines = [
        "# Paper 1 over the demonstrator's stance",
        "",
        f"{len(rows)} stances (body height x shoulder in front of the closed door x beside its handle x elbow swivel: "
        + " x ".join(f"{k} {list(v)}" for k, v in GRID.items())
        + f"), {len(ran)} within the person's reach; for each, the "
        "model trained from that person's demonstrations and Cases 1-3 on the door of make demo. The default stance "
        f"({stance_name(default)}) was chosen before any claim was looked at, as a plausible person pulling this "
        f"door: it "
        "is one row here, not the one that makes the claims hold.",
        "",
        "| stance | CDS x-y ratio mean (min..max) | major axis vs panel start / mid / end [deg] | "
        + " | ".join(SHORT)
        + " |",
        "|---|---|---|" + "---|" * len(CASE_CLAIMS),
    ]
    for r in rows:
        mark = " (default)" if all(r[k] == default[k] for k in GRID) else ""
        if not r["ran"]:
            lines.append(f"| {stance_name(r)}{mark} | not run: {r['reason']} | |" + " |" * len(CASE_CLAIMS))
            continue
        lines.append(
            f"| {stance_name(r)}{mark} | {r['xy_ratio_mean']:.2f} ({r['xy_ratio_min']:.2f}..{r['xy_ratio_max']:.2f}) | "
            f"{r['angle_start_deg']:.0f} / {r['angle_mid_deg']:.0f} / {r['angle_end_deg']:.0f} | "
            + " | ".join(r["verdicts"])
            + " |"
        )
    lines += ["", "## Which stances make which claims hold", ""]
    for k, name in enumerate(SHORT):
        held = [r for r in ran if r["verdicts"][k] == stats.HOLDS]
        failed = [r for r in ran if r["verdicts"][k] == stats.FAILS]
        same = [r for r in ran if r["verdicts"][k] == stats.NO_DIFF]
        line = (
            f"- {name}: holds in {len(held)} of {len(ran)} stances, fails in {len(failed)}, no measurable difference "
            f"in {len(same)}"
        )
        if held and failed:
            a = np.array([r["xy_ratio_mean"] for r in held])
            b = np.array([r["xy_ratio_mean"] for r in failed])
            ah = np.array([r["angle_mid_deg"] for r in held])
            bh = np.array([r["angle_mid_deg"] for r in failed])
            line += (
                f"; CDS x-y ratio {a.mean():.2f} +- {a.std():.2f} where it holds vs {b.mean():.2f} +- {b.std():.2f} "
                f"where it "
                f"fails, mid-opening major axis {ah.mean():.0f} vs {bh.mean():.0f} deg from the panel"
            )
        for key, vals in GRID.items():
            rate = [
                np.mean([r["verdicts"][k] == stats.HOLDS for r in ran if r[key] == v])
                if any(r[key] == v for r in ran)
                else float("nan")
                for v in vals
            ]
            line += f"; by {key}: " + ", ".join(f"{v} {100 * x:.0f} %" for v, x in zip(vals, rate))
        lines.append(line)
    lines += [
        "",
        f"Figure: fig_stance.png. {len(rows)} stances" + (f" in {wall_s:.0f} s." if wall_s == wall_s else "."),
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    ap.add_argument("--out", default="out/stance", help="output folder (default: %(default)s)")
    ap.add_argument(
        "--scene", default=str(locations.data("scenes") / "door.toml"), help="door scene (default: %(default)s)"
    )
    ap.add_argument("--workers", type=int, default=2, help="stances in parallel (default: %(default)s)")
    ap.add_argument(
        "--bus",
        choices=BUSES,
        default="shm",
        help="each run's CAN link: shm (shared memory, no network; default) or udpmc (udp_multicast: run "
        "inside a network namespace); lock-step runs give the same logs on either",
    )
    ap.add_argument("--engine", choices=ENGINES, default="ode", help=ENGINE_HELP)
    ap.add_argument("--report-only", action="store_true", help="remake report.md and the figure from stance.json")
    a = ap.parse_args(argv)
    if not 1 <= a.workers <= 8:
        ap.error("--workers must be in [1, 8]")
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    p = demonstrations.Person()
    default = {
        "height_m": p.height_m,
        "front_m": p.front_m,
        "lateral_m": p.lateral_m,
        "swivel_deg": math.degrees(p.swivel_rad),
    }
    if a.report_only:
        if not (out / "stance.json").exists():
            fail(f"{out / 'stance.json'}: missing (run the study first)")
        rows = json.loads((out / "stance.json").read_text())
        for r in rows:
            if not r["ran"] and "teach: " in r["reason"]:
                r["reason"] = "out of reach: " + r["reason"].split("teach: ", 1)[1].split(": stand closer")[0]
        figure(rows, out)
        study = json.loads((out / "study.json").read_text()) if (out / "study.json").exists() else {}
        report(rows, out, default, study.get("wall_s", float("nan")))
        print(f"stance_study: report in {out / 'report.md'}")
        return 0
    stances = [dict(zip(GRID, v)) for v in itertools.product(*GRID.values())]
    if not any(all(math.isclose(s[k], default[k]) for k in GRID) for s in stances):
        stances.append(default)
    t0 = time.monotonic()
    bar = Progress(len(stances), "stance", "stance study")

    def work(s, can_uri):
        try:
            return run_stance(s, out, can_uri, a.scene, a.engine)
        finally:
            bar.step()

    with bar:
        rows = map_on_buses(work, stances, a.workers, a.bus, first_slot=100)
    print(f"stance_study: {len(stances)} stances in {time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)
    strict_json.write(out / "stance.json", rows)
    strict_json.write(out / "study.json", {"wall_s": time.monotonic() - t0, "workers": a.workers, "engine": a.engine})
    figure(rows, out)
    lines = report(rows, out, default, time.monotonic() - t0)
    print("\n".join(l for l in lines if l.startswith("- ")))
    print(f"stance_study: report in {out / 'report.md'}")
    if not any(r["ran"] for r in rows):
        fail("no stance could be run")
    return 0


if __name__ == "__main__":
    sys.exit(main())
