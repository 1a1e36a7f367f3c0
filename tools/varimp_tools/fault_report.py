"""The fault study's report (fault_study): out/faults/report.md and heatmap.png from cells.json. Where the measured
boundary lies, in delay and loss, and the Colgate-Schenkel bound for the same K, B and sample period
(fault_metrics.required_damping), with the numbers."""

import json
import pathlib
import re

import numpy as np

from varimp_tools.fault_metrics import DT_S, joint_delay_limits_ms, required_damping, stiffness_bound


def _grid(cells, study, variant):
    """{(delay, loss): cell} of one study's variant."""
    return {(c["delay_ms"], c["loss"]): c for c in cells if c["study"] == study and c["variant"] == variant}


def _verdict(c):
    if c["valid"]:
        return "ok"
    m = c["metrics"]
    if m.get("braked_at_s") is not None:
        return f"braked {m['braked_at_s']:.2f} s"
    return "invalid"


def _table(title, g, grid, value, unit):
    lines = [f"#### {title}", "", "| delay \\ loss | " + " | ".join(f"{100 * x:g} %" for x in grid["losses"]) + " |"]
    lines.append("|---" * (len(grid["losses"]) + 1) + "|")
    for d in grid["delays"]:
        row = []
        for loss in grid["losses"]:
            c = g.get((d, loss))
            v = c["metrics"].get(value) if c else None
            row.append(f"{_verdict(c)}, {v:.3g} {unit}" if c and v is not None else (_verdict(c) if c else "-"))
        lines.append(f"| {d:g} ms | " + " | ".join(row) + " |")
    return lines + [""]


def boundary(g, grid, axis):
    """The largest delay (axis 'delay', at loss 0) or loss (axis 'loss', at delay 0) whose run stayed valid, and the
    first that did not (None: none failed)."""
    values = grid["delays"] if axis == "delay" else grid["losses"]
    cells = [g.get((v, 0.0) if axis == "delay" else (0.0, v)) for v in values]
    ok = [v for v, c in zip(values, cells) if c and c["valid"]]
    bad = [v for v, c in zip(values, cells) if c and not c["valid"]]
    return (max(ok) if ok else None), (min(bad) if bad else None)


def door_bound_lines(cells, grid):
    """Per r: K and B as the controller ran them, the delay the bound allows, and the one measured."""
    lines = [
        "| r | K [N/m] | B [Ns/m] | KT/2 + B [Ns/m] | bound, b = 0 | bound, b = B: K_max at 0 / 1 / 2 / 5 / 10 ms "
        "[N/m] | bound's largest delay | measured largest delay (loss 0) | measured largest loss (delay 0) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in grid["door_r"]:
        g = _grid(cells, "door", f"{r:g}")
        base = g.get((0.0, 0.0))
        if not base or "K_trans_N_m" not in base["metrics"]:
            continue
        K, B = base["metrics"]["K_trans_N_m"], base["metrics"]["D_trans_Ns_m"]
        kmax = [stiffness_bound(B, DT_S, round(d)) for d in (0, 1, 2, 5, 10)]
        allowed = [d for d in grid["delays"] if K <= stiffness_bound(B, DT_S, round(d))]
        ok_d, bad_d = boundary(g, grid, "delay")
        ok_l, bad_l = boundary(g, grid, "loss")
        lines.append(
            f"| {r:g} | {K:.0f} | {B:.1f} | {required_damping(K, B, DT_S):.1f} | not passive (b < {B:.1f}) | "
            + " / ".join(f"{k:.0f}" for k in kmax)
            + f" | {max(allowed) if allowed else 'none'} ms | {ok_d} ms"
            + (f" (fails at {bad_d} ms)" if bad_d is not None else " (none failed)")
            + f" | {100 * ok_l:g} %"
            + (f" (fails at {100 * bad_l:g} %)" if bad_l is not None else "")
            + " |"
        )
    return lines


def variants(grid):
    return [("door", f"{r:g}", f"door, r = {r:g}") for r in grid["door_r"]] + [
        ("field", law, f"field_nonrep, {law}") for law in grid["laws"]
    ]


def delay_lines(cells, grid):
    """Per variant: the delayed-damping limit of its weakest joint (fault_metrics.joint_delay_limits_ms) against the
    measured boundary in delay, and the joint the failing run named."""
    lines = [
        "| loop | weakest joint | tau* = (pi/2) I/c [ms] | measured largest delay (loss 0) | first that failed | "
        "the joint its reason names |",
        "|---|---|---|---|---|---|",
    ]
    for study, variant, title in variants(grid):
        g = _grid(cells, study, variant)
        base = g.get((0.0, 0.0))
        if not base or "D_rot_mean" not in base["metrics"]:
            continue
        m = base["metrics"]
        limits = joint_delay_limits_ms(m["q0_rad"], np.array(m["D_trans_mean"]), np.array(m["D_rot_mean"]))
        j = int(np.argmin(limits))
        ok_d, bad_d = boundary(g, grid, "delay")
        failed = g.get((bad_d, 0.0)) if bad_d is not None else None
        named = re.search(r"joint (\d)", failed["invalid_reason"] or "") if failed else None
        lines.append(
            f"| {title} | {j + 1} | {limits[j]:.1f} | {ok_d} ms | {bad_d if bad_d is not None else 'none'} ms | "
            f"{named.group(1) if named else '-'} |"
        )
    return lines


def figure(cells, grid, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(st, v, t, "tank_min_J" if st == "door" else "tracking_rms_m") for st, v, t in variants(grid)]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.2), squeeze=False)
    for ax, (study, variant, title, value) in zip(axes[0], panels):
        g = _grid(cells, study, variant)
        ok = np.array(
            [[1.0 if g.get((d, x), {}).get("valid") else 0.0 for x in grid["losses"]] for d in grid["delays"]]
        )
        ax.imshow(ok, cmap="RdYlGn", vmin=0, vmax=1, origin="lower", aspect="auto")
        for i, d in enumerate(grid["delays"]):
            for j, x in enumerate(grid["losses"]):
                c = g.get((d, x))
                v = c["metrics"].get(value) if c else None
                ax.text(j, i, "-" if v is None else f"{v:.2g}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(grid["losses"])), [f"{100 * x:g}" for x in grid["losses"]])
        ax.set_yticks(range(len(grid["delays"])), [f"{d:g}" for d in grid["delays"]])
        ax.set_xlabel("frame loss [%]")
        ax.set_ylabel("state delay [ms]")
        ax.set_title(f"{title}\n({'tank min [J]' if study == 'door' else 'tracking rms [m]'})", fontsize=8)
    fig.suptitle("valid (green) or not (red) per delay and loss", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(out):
    out = pathlib.Path(out)
    data = json.loads((out / "cells.json").read_text())
    cells, grid = data["cells"], data["grid"]
    figure(cells, grid, out / "heatmap.png")
    valid = sum(1 for c in cells if c["valid"])
    lines = [
        "# Fault study: delay and loss against passivity",
        "",
        f"{len(cells)} lock-step runs ({valid} valid) in {data['wall_s']:.0f} s (`make fault-study`). Loss: the fault "
        "model on both links (`faulty:drop=L,seed=N,clock=steps:URI`); delay: the plant's `--state-delay-ms` (the "
        "state the controller answers is that old). A lost state or command is a missed step; the plant brakes "
        "after 3 ms of them (its watchdog).",
        "",
        "![valid cells per delay and loss](heatmap.png)",
        "",
        "## Where the boundary lies, against the Colgate-Schenkel bound",
        "",
        "K, B: the controller's translational stiffness and damping (largest eigenvalue, mean over the run at no "
        "fault); T = 1 ms. The bound b > KT/2 + |B| (with a delay of n steps, evaluated on the unit circle: "
        "fault_metrics.required_damping) asks for physical damping at the port; the door scene's arm has no joint "
        "friction (b = 0), so read literally it calls no cell passive. Counting the controller's own damping as the "
        "dissipation (b = B, no virtual damping) gives the largest K it allows at each delay, and so the largest "
        "delay for the run's K.",
        "",
        *door_bound_lines(cells, grid),
        "",
        "The bound's |B| term is the hazard of a damper fed a delayed velocity: with the delay, the joint whose "
        "inertia is smallest against the controller's damping goes first. Its limit, tau* = (pi/2) I/c for a damper c "
        "on an inertia I fed a velocity tau old (I = M_jj, c = (J^T diag(D_trans, D_rot) J)_jj at the start posture):",
        "",
        *delay_lines(cells, grid),
        "",
        "## Every cell",
        "",
    ]
    for study, variant, title in variants(grid):
        what = (
            ("tank's lowest level", "tank_min_J", "J") if study == "door" else ("tracking rms", "tracking_rms_m", "m")
        )
        name = f"Door, Case 1, r = {variant}" if study == "door" else title
        lines += _table(f"{name}: {what[0]}", _grid(cells, study, variant), grid, what[1], what[2])
    lines += ["## Reasons", ""]
    lines += [f"- {c['name']}: {c['invalid_reason']}" for c in cells if not c["valid"]] or ["- every run valid"]
    (out / "report.md").write_text("\n".join(lines) + "\n")
