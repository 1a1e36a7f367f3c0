"""Paper 2's report from metrics.json's rows: the method paragraph, the tables (per law, per level, per subject,
the work budget) and the claims (paper2_judge, rendered by registry). Pure: rows and the plan in, markdown lines
out; the figures are guided_figures'."""

import pathlib

import numpy as np

from varimp_tools.experiments import paper2_judge, registry, stats
from varimp_tools.experiments.guided_plan import CONFIG_SET, LAW_NAMES
from varimp_tools.experiments.guided_rows import improvements, mean, mean_std, values, work_table  # noqa: F401
from varimp_tools.experiments.paper2_claims import ERROR_KEY, ERROR_WORDS

ERROR_ROWS = {
    "E": (
        ("E", "total error E, e = x - x_h (the target) [m s]"),
        ("E_path", "E_path, e = distance to the path [m s]"),
        ("E_r", "E_r, eq. 13's e = x - x_r [m s]"),
    ),
    "E_path": (
        ("E_path", "total error E_path, e = distance to the reference shape [m s]"),
        ("E", "E, e = x - x_h (the moving target) [m s]"),
        ("E_r", "E_r, eq. 13's e = x - x_r [m s]"),
    ),
}
OTHER_ROWS = (
    ("J", "effort J [J]"),
    ("E_3d", "E_3d, 3-D [m s]"),
    ("J_3d", "J_3d, 3-D [J]"),
    ("rms_err_mm", "RMS tracking error [mm]"),
    ("f_h_peak_N", "peak human force [N]"),
    ("window_s", "task window [s]"),
)


def practice_text(plan):
    """What the simulated subjects practised before the recorded trials (sentence for the report)."""
    h = plan["scene"]["human"]
    if not h["practised"]:
        return "The operator is unpractised (human.practised = false): eq. 2 with the arm's own K_h, K_hv."
    bad = [p for p in plan.get("practice", []) if not p["valid"]]
    return (
        f"Each subject practised each condition{' at each level' if plan['levels'] else ''} for "
        f"{plan.get('practice_trials', 0)} trials before the recorded ones (sim_plant/scene/human_practice.hpp: an "
        f"internal "
        f"model of the task's forces learned trial by trial, retention {h['practice_retention']}, rate "
        f"{h['practice_rate']}, "
        f"and co-contraction against the field's divergence, x {h['cocontraction']}); "
        f"{len(plan.get('practice', [])) - len(bad)} of {len(plan.get('practice', []))} practice runs valid"
        + (f" (invalid: {', '.join(p['name'] for p in bad)})" if bad else "")
        + "."
    )


def header(plan, rows, error):
    """The method paragraph: design, laws, configs, practice, the metrics and which E the claims judge."""
    rep = plan["repetitive"]
    recorded = [r for r in rows if not r.get("unpractised")]
    invalid = [r for r in recorded if not r["valid"]]
    distinct = len({(r.get("E"), r.get("J")) for r in recorded if r["valid"]})
    lines = [
        f"# Paper 2, {plan['experiment']}: simulated subjects on the simulated Panda",
        "",
        f"Base scene {pathlib.Path(plan['base_scene']).name}; {len(plan['subjects'])} subjects x {plan['trials']} "
        f"trials; "
        f"laws: {', '.join(LAW_NAMES[l] for l in plan['laws'])}; controller configs "
        f"configs/paper2/{CONFIG_SET[plan['experiment']]}_<law>.toml (paper 2's parameters for this experiment: the "
        f"table in firmware/laws/guided_laws.h). " + practice_text(plan) + " "
        f"E = int ||e|| dt (eq. 29) and J = int |f_h' v| dt ({'eq. 27' if rep else 'eq. 25'}) over the task window "
        f"({'the last iteration' if rep else 'the pass'}: from the target's first to its last moving step) in the task "
        f"plane (x, y: paper 2's n = 2); E_3d / J_3d: the same window in 3-D. The E claims are judged on "
        f"{'E_path, ' if error == 'E_path' else 'E, '}{ERROR_WORDS[error]}: "
        + (
            'the subjects traced "a reference shape previously traced by the robot" and paper 2 speaks of a "path '
            'error"; E against the moving target is beside. '
            if error == "E_path"
            else 'the H-MAN\'s subjects tracked "the target displayed on the GUI". '
        )
        + "E_r is eq. 13's e = x - x_r, beside: only the learning laws track eq. 5's x_r, which under control off and "
        "the velocity-based law drifts with the force the human holds against the environment, so there it measures "
        "the admittance model, not the task (guided_metrics). P_E, P_F (eqs. 30-31): ratio of the means over trials. "
        "Verdicts take one sample per subject (a subject's trials are repeated measures, which differ by the trial's "
        "timing), or the trials of a single subject. Mean +- std over the valid runs: "
        f"{len(recorded) - len(invalid)} of {len(recorded)} valid, {distinct} distinct.",
        "",
    ]
    if invalid:
        lines += (
            ["## Invalid runs (excluded from every number below)", ""]
            + [f"- {r['name']}: {r['invalid_reason']}" for r in invalid]
            + [""]
        )
    return lines


def levels_table(plan, rows, error):
    """P_E and P_F per level (Fig. 6's numbers), the human's force per level, the unpractised operator and the
    iteration count."""
    laws, levels, learn = plan["laws"], plan["levels"], plan["laws"][-1]
    pe, pf = improvements(rows, laws, levels, error)
    lines = [
        "| level | P_E velocity [%] | P_E learning [%] | P_F velocity [%] | P_F learning [%] |"
        " P_E / P_F learning, paired per trial [%] |",
        "|---|---|---|---|---|---|",
    ]
    for i, L in enumerate(levels):
        c = [
            stats.num(v, ".1f")
            for v in (
                pe[laws[1]][i][0],
                pe[learn][i][0],
                pf[laws[1]][i][0],
                pf[learn][i][0],
                pe[learn][i][1],
                pe[learn][i][2],
                pf[learn][i][1],
                pf[learn][i][2],
            )
        ]
        lines.append(f"| {L} | {c[0]} | {c[1]} | {c[2]} | {c[3]} | {c[4]} +- {c[5]} / {c[6]} +- {c[7]} |")
    lines += levels_force_table(rows, laws, levels) + unpractised_lines(rows)
    if plan["repetitive"]:
        still = lambda L: np.min(
            [
                min(r["still_run_s"])
                for r in rows
                if r["valid"] and r["law"] == learn and r["level"] == L and r["still_run_s"]
            ]
            or [np.nan]
        )
        lines += [
            "",
            "Iterations counted by paper 2's rule with impedance learning (mean over trials): "
            + ", ".join(f"L{L} {stats.num(mean(rows, learn, 'iterations_counted', L), '.1f')}" for L in levels)
            + f" of {plan['scene']['human']['iterations']} passes; shortest still spell between passes: "
            + ", ".join(f"L{L} {stats.num(still(L), '.2f')} s" for L in levels),
        ]
    return lines


def levels_force_table(rows, laws, levels):
    """The human's peak force per level and law (mean over trials), beside the applied disturbance's and the arm's
    co-contracted stiffness: the practised subject stays below the controller's 60 N bound."""
    lines = [
        "",
        "The human's peak force in the plane over a trial [N] (mean over trials; the applied disturbance's peak "
        "beside), and the practised arm's stiffness along x / y [N/m]:",
        "",
        "| level | " + " | ".join(f"{LAW_NAMES[l]}: human / disturbance" for l in laws) + " | arm K_h |",
        "|---|" + "---|" * (len(laws) + 1),
    ]
    for L in levels:
        K = next(
            (r["human_K_N_m"] for r in rows if r["level"] == L and r.get("human_K_N_m") and not r.get("unpractised")),
            [None] * 2,
        )
        lines.append(
            f"| {L} | "
            + " | ".join(
                f"{stats.num(mean(rows, l, 'f_h_peak_N', L), '.1f')} / {stats.num(mean(rows, l, 'd_peak_N', L), '.1f')}"
                for l in laws
            )
            + " | "
            + " / ".join(stats.num(k, ".0f") if k is not None else "-" for k in K)
            + " |"
        )
    return lines


def unpractised_lines(rows):
    """What the unpractised operator of eq. 2 (human.practised = false) does at the top level (its runs are no
    sample)."""
    runs = [r for r in rows if r.get("unpractised")]
    if not runs:
        return []
    return [
        "",
        f"The unpractised operator (human.practised = false: eq. 2 with the arm's own K_h ~ 300 N/m, no internal "
        f"model) at L{runs[0]['level']}, one trial per law, not in any statistic:",
        "",
    ] + [
        f"- {LAW_NAMES[r['law']]}: "
        + (f"peak human force {r['f_h_peak_N']:.1f} N, " if "f_h_peak_N" in r else "")
        + ("valid" if r["valid"] else f"invalid: {r['invalid_reason']}")
        for r in runs
    ]


def field_table(plan, rows, error):
    """One experiment without levels: every metric per law, the P_E / P_F rows and the per-subject table."""
    laws = plan["laws"]
    lines = ["| | " + " | ".join(LAW_NAMES[l] for l in laws) + " |", "|---|" + "---|" * len(laws)]
    for key, label in ERROR_ROWS[error] + OTHER_ROWS:
        lines.append(
            f"| {label} | "
            + " | ".join("%s +- %s" % tuple(map(stats.num, mean_std(rows, l, key))) for l in laws)
            + " |"
        )
    if plan["repetitive"]:
        lines.append(
            f"| {error} first / last iteration [m s] | "
            + " | ".join(
                "%s / %s" % (stats.num(mean(rows, l, f"{error}_first")), stats.num(mean(rows, l, f"{error}_last")))
                for l in laws
            )
            + " |"
        )
    lines.append(
        "| learned-disturbance error (second half) | "
        + " | ".join(
            ("%s %% +- %s %%" % tuple(stats.num(100 * x, ".0f") for x in mean_std(rows, l, "d_hat_rel_err")))
            if l in ("adaptive", "ilc")
            else "-"
            for l in laws
        )
        + " |"
    )
    pe, pf = improvements(rows, laws, [None], error)
    for law in laws[1:]:
        e, f = pe[law][0], pf[law][0]
        lines.append(
            f"| P_E / P_F, {LAW_NAMES[law]} [%] | "
            + " | ".join(
                (
                    "%s / %s (paired %s +- %s / %s +- %s)"
                    % tuple(stats.num(v, ".1f") for v in (e[0], f[0], e[1], e[2], f[1], f[2]))
                    if l == law
                    else "-"
                )
                for l in laws
            )
            + " |"
        )
    lines += [
        "",
        f"Per subject (mean over trials): {error} [m s] / J [J]",
        "",
        "| subject | " + " | ".join(laws) + " |",
        "|---|" + "---|" * len(laws),
    ]
    for si in range(1, len(plan["subjects"]) + 1):
        lines.append(
            f"| {si} | "
            + " | ".join(
                "%s / %s" % (stats.num(mean(rows, l, error, None, si)), stats.num(mean(rows, l, "J", None, si)))
                for l in laws
            )
            + " |"
        )
    return lines


def report(plan, rows):
    """The report's lines before its figures, and the claims' verdicts (for claims.json)."""
    error = ERROR_KEY.get(plan["experiment"], "E")
    lines = header(plan, rows, error)
    lines += levels_table(plan, rows, error) if plan["levels"] else field_table(plan, rows, error)
    verdicts = [v.record() for v in paper2_judge.judge(plan["experiment"], rows, plan["laws"], plan["levels"])]
    lines += ["", "## Paper 2's claims against our data", ""] + [registry.render(c) for c in verdicts]
    lines += work_table(rows, plan["laws"], plan["levels"] or [None])
    return lines, verdicts
