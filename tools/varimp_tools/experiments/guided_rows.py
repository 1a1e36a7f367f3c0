"""Paper 2's result rows (metrics.json) as numbers per law, level and subject: values, means, the improvements
P_E / P_F of eqs. 30-31 and the work budget table. Pure; guided_report and guided_figures read them."""

import numpy as np

from varimp_tools import guided_metrics
from varimp_tools.experiments import stats
from varimp_tools.experiments.guided_plan import LAW_NAMES


def values(rows, law, key, level=None, subject=None):
    """key over the valid recorded runs of a law (and level, subject); the unpractised operator's are no sample."""
    return [
        r[key]
        for r in rows
        if r["valid"]
        and r["law"] == law
        and r["level"] == level
        and key in r
        and (subject is None or r["subject"] == subject)
        and not r.get("unpractised")
    ]


def mean(rows, law, key, level=None, subject=None):
    v = values(rows, law, key, level, subject)
    return float(np.mean(v)) if v else float("nan")


def mean_std(rows, law, key, level=None):
    v = values(rows, law, key, level)
    return (float(np.mean(v)), float(np.std(v))) if v else (float("nan"), float("nan"))


def improvements(rows, laws, levels, error):
    """P_E and P_F (eqs. 30-31) of each law against control off at each level: {law: [(P, paired, +-), ..]}."""
    pe = {
        l: [
            guided_metrics.improvement_percent(values(rows, "off", error, L), values(rows, l, error, L)) for L in levels
        ]
        for l in laws[1:]
    }
    pf = {
        l: [guided_metrics.improvement_percent(values(rows, "off", "J", L), values(rows, l, "J", L)) for L in levels]
        for l in laws[1:]
    }
    return pe, pf


def work_table(rows, laws, levels):
    """The work budget on the arm's motion per law (and level) over the task window [J]."""
    lvl = levels != [None]
    keys = ("J", "W_h_drive_J", "W_h_brake_J", "W_env_J", "W_law_J", "W_dhat_J")
    lines = [
        "",
        "## Work on the arm's motion over the task window [J] (mean over valid trials)",
        "",
        "| "
        + ("level | " if lvl else "")
        + "law | J | human drives | human brakes | environment | law's u | of it -d^ |",
        "|---" * (7 + lvl) + "|",
    ]
    for L in levels:
        for law in laws:
            lines.append(
                "| "
                + (f"{L} | " if lvl else "")
                + f"{LAW_NAMES[law]} | "
                + " | ".join(stats.num(mean(rows, law, k, L), "+.3f") for k in keys)
                + " |"
            )
    return lines


# the report's error rows: the E the claims judge first, then the others
