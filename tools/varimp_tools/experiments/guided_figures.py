"""Paper 2's figures from metrics.json's rows and the first valid run's series: Fig. 6 over the levels, the tracking
error with the learned against the applied disturbance, and E per subject (Figs. 7 / 11). Saved by plots.save."""

import numpy as np

from varimp_tools import plots
from varimp_tools.experiments.guided_plan import LAW_NAMES
from varimp_tools.experiments.guided_report import improvements, mean, mean_std

COLOR = {"off": "tab:red", "velocity": "tab:blue", "adaptive": "tab:green", "ilc": "tab:green"}  # paper 2's Figs. 4-5


def fig6_levels(path, plan, rows, error):
    """Top: P_E and P_F of each law over control off per level; bottom: each condition's own E and J (mean +- std)."""
    laws, levels = plan["laws"], plan["levels"]
    pe, pf = improvements(rows, laws, levels, error)
    fig, ax = plots.plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for law in laws[1:]:
        ax[0, 0].plot(levels, [p[0] for p in pe[law]], "o-", color=COLOR[law], label=LAW_NAMES[law])
        ax[0, 1].plot(levels, [p[0] for p in pf[law]], "o-", color=COLOR[law], label=LAW_NAMES[law])
    for law in laws:
        for j, key in enumerate((error, "J")):
            m = [mean_std(rows, law, key, L) for L in levels]
            ax[1, j].errorbar(
                levels,
                [v[0] for v in m],
                [v[1] for v in m],
                marker="o",
                capsize=3,
                color=COLOR[law],
                label=LAW_NAMES[law],
            )
    ax[0, 0].set_ylabel("P_E [%] (eq. 30)")
    ax[0, 1].set_ylabel("P_F [%] (eq. 31)")
    ax[1, 0].set_ylabel("E [m s] (eq. 29)")
    ax[1, 1].set_ylabel("J [J] (eq. 27)" if plan["repetitive"] else "J [J] (eq. 25)")
    for x in ax.ravel():
        x.legend(fontsize=8)
    for x in ax[1]:
        x.set_xlabel("level L")
    fig.suptitle("Paper 2, Fig. 6: improvement over control off at each level (top), each condition's E and J (bottom)")
    plots.save(fig, path)


def error_disturbance(path, plan, series):
    """The tracking error of each law's first valid run, and the learning law's learned against applied d."""
    laws = plan["laws"]
    fig, ax = plots.plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for law in laws:
        if (None, law) in series:
            t, err, d, d_hat, w = series[(None, law)]
            ax[0].plot(t, 1e3 * err, label=LAW_NAMES[law])
    t, err, d, d_hat, w = series[(None, laws[-1])]
    ax[0].axvspan(t[w][0], t[w][-1], color="0.9", label="task window")
    for i, style in ((0, "-"), (1, "--")):
        ax[1].plot(t, d[:, i], "k" + style, lw=1, label=f"applied d_{'xy'[i]}")
        ax[1].plot(t, d_hat[:, i], "r" + style, lw=1, label=f"learned d_{'xy'[i]}")
    ax[0].set_ylabel("|x - x_h| in the plane [mm]")
    ax[1].set_ylabel("disturbance [N]")
    ax[1].set_xlabel("time [s]")
    ax[0].legend(fontsize=8)
    ax[1].legend(fontsize=8, ncol=2)
    fig.suptitle(
        f"Paper 2 ({plan['experiment']}): tracking error, and learned vs applied disturbance (first valid run)"
    )
    plots.save(fig, path)


def subjects_bar(path, plan, rows):
    fig, ax = plots.plt.subplots(figsize=(8, 4))
    x = np.arange(1, len(plan["subjects"]) + 1)
    for i, law in enumerate(plan["laws"]):
        ax.bar(x + 0.25 * (i - 1), [mean(rows, law, "E", None, s) for s in x], 0.25, label=LAW_NAMES[law])
    ax.set_xlabel("subject")
    ax.set_ylabel("E [m s]")
    ax.legend(fontsize=8)
    ax.set_title("Paper 2, Figs. 7 / 11: total error per subject")
    plots.save(fig, path)


def figures(out, plan, rows, series, error):
    """The experiment's figures into out; their file names."""
    if plan["levels"]:
        fig6_levels(out / "fig6_levels.png", plan, rows, error)
        return ["fig6_levels.png"]
    if (None, plan["laws"][-1]) not in series:
        return []
    error_disturbance(out / "fig_error_disturbance.png", plan, series)
    subjects_bar(out / "fig_subjects.png", plan, rows)
    return ["fig_error_disturbance.png", "fig_subjects.png"]
