"""Paper 1's figures from the door runs' series (door_analysis.analyse): Fig. 5a-b (error and control input along the
arc and the panel), Fig. 4a (paths and stiffness ellipses), Fig. 4b (the tank) and Fig. 5c (the intervention).
Saved by plots.save."""

import math

import numpy as np

from varimp_tools import plots
from varimp_tools.experiments.door_plan import CASES

COLORS = {"case1": "tab:green", "case2": "tab:orange", "case3": "tab:blue"}


def label(name):
    return name.replace("case", "Case ")


def error_and_input(path, data):
    """Fig. 5a-b: tracking error and control input, free (along the arc) and constrained (along the panel)."""
    fig, ax = plots.plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for name in CASES:
        d = data[name]
        for (i, j), key, what in (
            ((0, 0), "e_f", "tracking error, free [mm]"),
            ((1, 0), "e_c", "tracking error, constrained [mm]"),
            ((0, 1), "U_f", "control input, free [N]"),
            ((1, 1), "U_c", "control input, constrained [N]"),
        ):
            ax[i, j].plot(d["t"], d[key] * (1e3 if key.startswith("e") else 1.0), color=COLORS[name], label=label(name))
            ax[i, j].set_ylabel(what)
    for a in ax[1]:
        a.set_xlabel("time [s]")
    ax[0, 0].legend()
    fig.suptitle(
        "Paper 1, Fig. 5a-b: tracking error and interaction force (control input; hinge off its nominal place)"
    )
    plots.save(fig, path)


def stiffness_ellipse(d, i, largest_m=0.04):
    """The x-y stiffness's ellipse at step i, half-axes proportional to the eigenvalues (as Fig. 3, plots.py, and
    paper 1), the largest largest_m: points (2, 60) about the TCP."""
    K = np.array([[d["kxx"][i], d["kxy"][i]], [d["kxy"][i], d["kyy"][i]]])
    w, V = np.linalg.eigh(K)
    s = largest_m / max(w.max(), 1e-9)
    ang = np.linspace(0, 2 * np.pi, 60)
    pts = V @ np.vstack([w[0] * s * np.cos(ang), w[1] * s * np.sin(ang)])
    return d["x"][i] + pts[0], d["y"][i] + pts[1]


def paths_and_stiffness(path, plan, data):
    """Fig. 4a: each case's executed path against the planned (nominal) and the real door's arc, with ellipses."""
    fig, ax = plots.plt.subplots(1, 3, figsize=(13, 4.5), sharey=True)
    hinge = np.array(plan["nominal_hinge_m"]) + np.array(plan["hinge_offset_m"])
    nominal = np.array(plan["nominal_hinge_m"])
    th = np.linspace(0, plan["target_rad"] * 1.05, 100)
    for a, name in zip(ax, CASES):
        d = data[name]
        a.plot(d["x"], d["y"], "k-", lw=1)
        a.plot(
            nominal[0] - plan["radius_m"] * np.sin(th),
            nominal[1] - plan["radius_m"] * np.cos(th),
            "b:",
            lw=1,
            label="planned (nominal door)",
        )
        # the real door: its handle starts at the start TCP (grasped there), turning about the real hinge
        r0 = np.array([d["x"][0], d["y"][0]]) - hinge
        phi0 = math.atan2(r0[1], r0[0])
        a.plot(
            hinge[0] + np.linalg.norm(r0) * np.cos(phi0 - th),
            hinge[1] + np.linalg.norm(r0) * np.sin(phi0 - th),
            "r:",
            lw=1,
            label="real door arc",
        )
        for i in np.linspace(0, len(d["t"]) - 1, 8).astype(int):
            a.plot(*stiffness_ellipse(d, i), color="tab:green", lw=1)
        a.set_title(label(name))
        a.set_xlabel("x [m]")
        a.set_aspect("equal")
    ax[0].set_ylabel("y [m]")
    ax[0].legend(loc="lower left", fontsize=8)
    fig.suptitle(
        "Paper 1, Fig. 4a: executed paths and translational stiffness ellipses (x-y; half-axes proportional to "
        "the eigenvalues, the largest 4 cm)"
    )
    plots.save(fig, path)


def tank(path, plan, data):
    """Fig. 4b: each case's tank energy against T_l."""
    fig, ax = plots.plt.subplots(figsize=(7, 4))
    for name in CASES:
        ax.plot(data[name]["t"], data[name]["tank"], color=COLORS[name], label=label(name))
    ax.axhline(plan["tank_T_low_J"], color="k", ls="--", lw=1, label="T_l")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tank energy [J]")
    ax.legend()
    ax.set_title("Paper 1, Fig. 4b: tank energy")
    plots.save(fig, path)


def intervention(path, plan, d):
    """Fig. 5c: the door's angle, the error against the planner's 50 mm, the stiffness and the tank, the window
    shaded."""
    torque, t0, t1 = plan["intervention"]
    fig, ax = plots.plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax[0].plot(d["t"], d["angle"], label="door angle [rad]")
    ax[1].plot(d["t"], 1e3 * np.hypot(d["e_c"], d["e_f"]), label="|tracking error| [mm]")
    ax[1].axhline(50, color="k", ls="--", lw=1, label="planner stops (50 mm)")
    for key in ("kxx", "kyy", "kxy"):
        ax[2].plot(d["t"], d[key], label=f"K_{key[1:]}")
    ax[3].plot(d["t"], d["tank"], label="tank [J]")
    for a in ax:
        a.axvspan(t0, t1, color="gold", alpha=0.3)
        a.legend(loc="upper left", fontsize=8)
    ax[2].set_ylabel("N/m")
    ax[3].set_xlabel("time [s]")
    fig.suptitle(f"Paper 1, Fig. 5c: {torque} N at the handle against the opening from {t0} to {t1} s (Case 1)")
    plots.save(fig, path)


def figures(plan, data, out):
    """The experiment's figures into out; their file names."""
    error_and_input(out / "fig5ab_error_force.png", data)
    paths_and_stiffness(out / "fig4a_paths_stiffness.png", plan, data)
    tank(out / "fig4b_tank.png", plan, data)
    names = ["fig5ab_error_force.png", "fig4a_paths_stiffness.png", "fig4b_tank.png"]
    if "intervention" in data:
        intervention(out / "fig5c_intervention.png", plan, data["intervention"])
        names.append("fig5c_intervention.png")
    return names
