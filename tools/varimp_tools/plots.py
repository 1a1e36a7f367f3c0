"""Figures of paper 1, Fig. 3: demonstrated hand paths with stiffness ellipses (left) and the GMR
reproduction along a planned circular trajectory (right), both in the X-Y plane of O. The right figure
is computed by the firmware's GMR (varimp_math gmr), so it shows what the robot will use."""

import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402

from varimp_tools import atomic, locations  # noqa: E402

VARIMP_MATH = locations.program("varimp_math")
ELLIPSE_SCALE_M = 0.03  # semi-axis drawn for a CDS eigenvalue of 1


def save(fig, path, dpi=110):
    """Every figure of the tools is written here: laid out, saved atomically (a failed save leaves no partial PNG,
    varimp_tools.atomic) and closed."""
    fig.tight_layout()
    with atomic.temporary_beside(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)


def firmware_cds(model_path, X, varimp_math=VARIMP_MATH):
    lines = "".join(" ".join(repr(float(v)) for v in x) + "\n" for x in X)
    p = subprocess.run(
        [str(varimp_math), "gmr", "--model", str(model_path)], input=lines, capture_output=True, text=True, timeout=120
    )
    if p.returncode != 0:
        raise RuntimeError(f"varimp_math gmr failed: {p.stderr.strip()}")
    return np.array([[float(v) for v in line.split()] for line in p.stdout.splitlines()]).reshape(-1, 3, 3)


def add_ellipse(ax, center, C3, color):
    lam, V = np.linalg.eigh(C3[:2, :2])
    angle = np.degrees(np.arctan2(V[1, 1], V[0, 1]))
    ax.add_patch(
        Ellipse(
            center[:2],
            2 * ELLIPSE_SCALE_M * lam[1],
            2 * ELLIPSE_SCALE_M * lam[0],
            angle=angle,
            fill=False,
            color=color,
            lw=1,
        )
    )


def demonstrations_figure(path, demos, cds_per_demo, every=40):
    fig, ax = plt.subplots(figsize=(6, 5))
    for d, C in zip(demos, cds_per_demo):
        ax.plot(d.hand[:, 0], d.hand[:, 1], "k-", lw=1)
        for k in range(0, len(d.hand), every):
            add_ellipse(ax, d.hand[k], C[k], "tab:green")
    ax.set(xlabel="x [m] (robot base frame)", ylabel="y [m]", title="Demonstrations: hand paths and CDS (X-Y)")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    save(fig, path, 120)


def reproduction_figure(path, X, C):
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(X[:, 0], X[:, 1], "k-", lw=1.5, label="planned circular trajectory")
    for k in range(0, len(X), max(1, len(X) // 12)):
        add_ellipse(ax, X[k], C[k], "tab:green")
    ax.set(xlabel="x [m] (robot base frame)", ylabel="y [m]", title="GMR reproduction by the firmware (X-Y)")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    save(fig, path, 120)


def sweep_figure(path, curve, chosen):
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ks = [c[0] for c in curve]
    ax.plot(ks, [c[1] for c in curve], "o-")
    ax.axvline(chosen, color="tab:red", ls="--", label=f"K = {chosen}")
    ax.set(xlabel="K (components)", ylabel="converged average log-likelihood", title="GMM model selection")
    ax.legend()
    ax.grid(alpha=0.3)
    save(fig, path, 120)
