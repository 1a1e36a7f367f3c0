"""Paper 1's door report from the runs' metrics: the method paragraph, the cases' table, the claims (paper1_claims,
with the reasons the runs' diagnostics give, rendered by registry) and the intervention's paragraph. Pure: the plan
and metrics in, markdown lines out; the figures are door_figures'."""

import math

import numpy as np

from varimp_tools import config_keys
from varimp_tools.experiments import paper1_judge, registry, stats
from varimp_tools.experiments.door_plan import CASES, OPEN_S

DEFAULT_LAW = config_keys.default("ctrl_config", "door", "law")

# the report's table (and the README's): label, RMS key, peak key (over the opening phase)
TABLE_ROWS = [
    ("tracking error, free: RMS / peak [mm]", "e_free_rms_mm", "e_free_peak_mm"),
    ("tracking error, constrained: RMS / peak [mm]", "e_constrained_rms_mm", "e_constrained_peak_mm"),
    ("control input, free: RMS / peak [N]", "U_free_rms_N", "U_free_peak_N"),
    ("control input, constrained: RMS / peak [N]", "U_constrained_rms_N", "U_constrained_peak_N"),
    ("handle's force on the hand, free: RMS / peak [N]", "F_free_rms_N", "F_free_peak_N"),
    ("handle's force on the hand, constrained: RMS / peak [N]", "F_constrained_rms_N", "F_constrained_peak_N"),
]


def constrained_spread(m):
    """How far the cases' constrained errors lie apart, against the smallest measurable difference (stats.FLOOR):
    with a rigid grasp they are the planner's offset whatever the stiffness; with the compliant one they are not."""
    out = []
    for key, what in (
        ("e_constrained_rms_mm", "over the opening"),
        ("e_constrained_first_half_rms_mm", "over its first half"),
    ):
        v = [m[c][key] for c in CASES]
        spread = (max(v) - min(v)) / max(v)
        out.append(
            f"{what} {' / '.join(f'{x:.2f}' for x in v)} mm, {100 * spread:.1f} % apart ("
            + ("more" if spread > stats.FLOOR else "less")
            + f" than the {100 * stats.FLOOR:.0f} % a difference must exceed)"
        )
    return "Constrained error (RMS) of Cases 1 / 2 / 3: " + "; ".join(out) + "."


def stiffness_ratio_row(m):
    """The applied stiffness's x-y axis ratio along the opening, per case: mean (min..max)."""
    return (
        "| stiffness x-y axis ratio along the opening: mean (min..max) | "
        + " | ".join(
            f"{m[c]['k_xy_ratio_mean']:.2f} ({m[c]['k_xy_ratio_min']:.2f}..{m[c]['k_xy_ratio_max']:.2f})" for c in CASES
        )
        + " |"
    )


def door_claims(m, plan):
    """Paper 1's verdicts (experiments/paper1_claims.py, judged by paper1_judge.py) with the door report's reasons, as
    claims.json records."""
    return [v.record() for v in paper1_judge.judge(m, plan, door_reasons(m, plan))]


def door_reasons(m, plan):
    """Why a claim may not hold, from the runs' diagnostics: {claim id: text} (printed only where it does not)."""
    c1, c2, c3 = m["case1"], m["case2"], m["case3"]
    three = lambda key, f="{:.2f}": " / ".join(f.format(x[key]) for x in (c1, c2, c3))
    lag = (
        "the damping term resists the motion along the arc (eq. 25 has v_d = 0), so the stiffness holds D v there: the "
        f"damping along the arc {three('d_f_mean_Ns_m', '{:.1f}')} Ns/m at {three('v_f_rms_m_s', '{:.3f}')} m/s RMS "
        f"over "
        f"the stiffness {three('k_f_mean_N_m', '{:.0f}')} N/m gives a lag of {three('lag_free_rms_mm')} mm RMS, and "
        f"the "
        f"stiffness's x-y coupling carries the panel's error into the arc by {three('coupled_free_rms_mm')} mm RMS: "
        f"together "
        f"(-(k_fc e_c + d_f v_f) / k_f, each step) {three('predicted_free_rms_mm')} mm RMS"
        if plan.get("law", DEFAULT_LAW) == "eq25"
        else f"the stiffness along the arc averages {three('k_f_mean_N_m', '{:.0f}')} N/m over the opening and the "
        f"control input "
        f"along it {three('U_free_rms_N')} N RMS"
    )
    friction_N = plan["door_friction_Nm"] / plan["radius_m"]
    grasp = f"the {plan.get('grasp', 'rigid')} grasp" + (
        f" ({plan['grasp_stiffness_N_m']:.0f} N/m)" if plan.get("grasp") == "compliant" else ""
    )
    peak = (
        f"the control input along the panel peaks {three('U_constrained_peak_pct', '{:.0f}')} % of the way through "
        f"the opening, "
        f"where the stiffness along the panel is {three('k_c_at_U_peak_N_m', '{:.0f}')} N/m (its peak over the opening "
        f"{three('k_c_peak_N_m', '{:.0f}')} N/m)"
    )
    out = {
        "p1.fig5.free_error_lowest": lag,
        "p1.fig5.free_input_lowest": f"along the arc the control input turns the door against the hinge friction "
        f"({friction_N:.2f} N at the handle) and the door's inertia: its mean is "
        f"{three('U_free_mean_N')} N, the handle's force on the hand {three('F_free_rms_N')} N RMS",
        "p1.fig5.constrained_first_half_less": f"the planned path lies {three('plan_off_arc_first_half_rms_mm')} mm "
        f"(RMS) off "
        f"the real door's arc; {grasp} and the stiffness along the panel "
        f"({three('k_c_first_half_N_m', '{:.0f}')} N/m over the first half) share that offset",
        "p1.fig5.constrained_first_half_input_much_larger": peak,
        "p1.fig5.constrained_end_case3_larger": f"over the last 20 % of the opening the stiffness along the panel is "
        f"{three('k_c_end_N_m', '{:.0f}')} N/m and the constrained error "
        f"{three('e_constrained_end_mm', '{:.1f}')} mm; the CDS's x-y axis ratio along "
        f"the path is {plan['cds_xy_ratio_span'][0]:.2f}..{plan['cds_xy_ratio_span'][1]:.2f}",
        "p1.fig4b.full_stiffness_realised": f"the energy the varying stiffness took exceeded what the tank held above "
        f"T_l in "
        f"{sum(x['tank_cut_steps'] for x in (c1, c2, c3))} steps",
        "p1.fig4a.case2_more_elongated": f"the applied stiffness's x-y axis ratio along the opening: "
        f"{three('k_xy_ratio_mean')} "
        f"(Case 2's is the CDS's own, scaled; Case 1's the LQR's of it)",
    }
    out["p1.fig4a.case3_more_isotropic"] = out["p1.fig4a.case2_more_elongated"]
    out["p1.fig5.constrained_initial"] = (
        f"the hand starts at the handle, so each case starts with no error along the panel "
        f"({three('e_c_initial', '{:.2e}')} m over the opening's first 0.2 s) and no force "
        f"there ({three('U_c_initial', '{:.3f}')} N): paper 1 had an initial position mismatch"
    )
    out["p1.fig5.constrained_first_half_decreasing"] = (
        f"the planned circle about the nominal hinge drifts off the real door's "
        f"arc as the door opens ({three('plan_off_arc_first_half_rms_mm')} mm RMS "
        f"over the first half), so the error along the panel grows from 0"
    )
    out["p1.fig5.constrained_second_half_case3_flat"] = out["p1.fig5.constrained_first_half_decreasing"].replace(
        "first half", "opening"
    )
    if "intervention" in m:
        iv = m["intervention"]
        out["p1.fig5c.waits_then_completes"] = (
            f"the error never exceeded {1e3 * plan['max_error_m']:.0f} mm (peak "
            f"{max(iv['e_free_peak_mm'], iv['e_constrained_peak_mm']):.1f} mm)"
            if iv["paused_s"] <= 0
            else f"the door ended {math.degrees(plan['target_rad'] - iv['opened_angle_rad']):.1f} "
            f"deg short, done {iv['done']}"
        )
    return out


def method(plan):
    """The method paragraph: the door, the cases' rules, the demonstrator, the law, the timing and the grasp."""
    demo = plan.get("demonstrator")
    return (
        f"Door: radius {plan['radius_m']} m, nominal hinge {np.round(plan['nominal_hinge_m'], 4).tolist()} m, "
        f"real hinge off it by {plan['hinge_offset_m']} m; target {math.degrees(plan['target_rad']):.0f} deg. "
        f"Case 2 scale {plan['case2_scale']:.1f} (mean x-y stiffness-ellipse area equal to Case 1's along the path); "
        f"Case 3: Case 1's CDS at the start. Planner: "
        + (
            "the nominal circle (paper 1)"
            if plan.get("hinge_planner", "nominal") == "nominal"
            else "the circle about the hinge fitted to the hand path"
        )
        + ". GMR input: the measured TCP position. The tank's constant stiffness K_c is each case's average along the "
        "planned path (x-y diagonal "
        + ", ".join(f"Case {c} {K[0][0]:.0f}/{K[1][1]:.0f} N/m" for c, K in plan["K_c_N_m"].items())
        + "). "
        + (
            f"Demonstrator: a standing adult of {demo['height_m']} m, shoulder {demo['front_m']} m in front of the "
            f"closed "
            f"door and {demo['lateral_m']} m beside its handle, elbow swivel {demo['swivel_deg']:.0f} deg (the default "
            f"stance, chosen before any claim was looked at; make stance-study varies it); the CDS's x-y axis ratio "
            f"along "
            f"the path {plan['cds_xy_ratio_span'][0]:.2f}..{plan['cds_xy_ratio_span'][1]:.2f}, its major axis "
            f"{min(plan['cds_major_to_panel_deg']):.0f}..{max(plan['cds_major_to_panel_deg']):.0f} deg from the panel. "
            if demo
            else ""
        )
        + "Law: "
        + (
            "eq. 25 (v_d = 0: F = -D J dq + K e, as paper 1 ran it)"
            if plan.get("law", DEFAULT_LAW) == "eq25"
            else "eq. 24 (the planner v_d and the feedforward Lambda a_d + mu v_d)"
        )
        + f"; opening planned over {plan.get('open_s', OPEN_S):g} s (paper 1: 10 s); "
        f"grasp: {plan.get('grasp', 'rigid')}"
        + (
            f" ({plan['grasp_stiffness_N_m']:.0f} N/m, {plan['grasp_damping_Ns_m']:.0f} Ns/m: the soft hand)"
            if plan.get("grasp") == "compliant"
            else ""
        )
        + ". Constrained = along the panel (towards the real hinge), free = along the arc, during the opening phase: "
        "errors p - p_d; the control input, the task wrench the impedance commands (paper 1's \"interaction forces "
        "(control input)\", measured there by the Panda's external force observer; the claims on force use it), and "
        "beside it the handle's force on the hand."
    )


def cases_table(m, plan):
    """The three cases side by side (the README takes the same rows)."""
    lines = ["| | Case 1 (GMR + LQR) | Case 2 (GMR + scaled CDS) | Case 3 (constant CDS + LQR) |", "|---|---|---|---|"]
    for label, a_key, b_key in TABLE_ROWS:
        lines.append(f"| {label} | " + " | ".join(f"{m[c][a_key]:.2f} / {m[c][b_key]:.2f}" for c in CASES) + " |")
    lines.append(stiffness_ratio_row(m))
    lines.append(
        "| door angle at the end of the opening [rad] | "
        + " | ".join(f"{m[c]['opened_angle_rad']:.3f}" for c in CASES)
        + " |"
    )
    lines.append(
        f"| lowest tank energy [J] (T_l = {plan['tank_T_low_J']}) | "
        + " | ".join(f"{m[c]['tank_min_J']:.3f}" for c in CASES)
        + " |"
    )
    lines.append(
        "| steps the tank cut the varying stiffness | " + " | ".join(str(m[c]["tank_cut_steps"]) for c in CASES) + " |"
    )
    return lines + ["", constrained_spread(m)]


def intervention_lines(m, plan):
    """Fig. 5c's run: the force, the door's end angle, the planner's wait and the GMR input held."""
    if "intervention" not in m:
        return []
    iv = m["intervention"]
    torque, t0, t1 = plan["intervention"]
    return [
        "",
        f"## External intervention (Fig. 5c): {torque} N at the handle against the opening from {t0} s to {t1} s, "
        "Case 1",
        "",
        f"Door angle at the end of the opening {iv['opened_angle_rad']:.3f} rad (target {plan['target_rad']:.3f}); "
        "peak tracking error "
        f"{max(iv['e_free_peak_mm'], iv['e_constrained_peak_mm']):.1f} mm; the planner waited (error above "
        f"{1e3 * plan['max_error_m']:.0f} mm) for {iv['paused_s']:.2f} s; the GMR input was held for "
        f"{iv['still_in_window_s']:.2f} s of the window (largest step-to-step change of K there "
        f"{stats.num(iv['K_change_in_window_N_m'], '.3g')} N/m); lowest tank {iv['tank_min_J']:.3f} J; "
        + ("valid" if iv["valid"] else f"INVALID: {iv['invalid_reason']}")
        + ".",
    ]


def report(plan, m, counts, figs):
    """report.md's lines and the claims' records (claims.json)."""
    lines = ["# Door opening, paper 1 (Section III), reproduced in simulation", "", method(plan), ""] + cases_table(
        m, plan
    )
    bad = [n for n in plan["runs"] if not m[n]["valid"]]
    if bad:
        lines += ["", "## Invalid runs (their claims are not measured)", ""] + [
            f"- {n}: {m[n]['invalid_reason']}" for n in bad
        ]
    verdicts = door_claims(m, plan)
    lines += ["", "## Paper 1's claims against our data", ""] + [registry.render(c) for c in verdicts]
    lines += intervention_lines(m, plan)
    lines += [
        "",
        "Figures: "
        + ", ".join(figs)
        + ". Logs: "
        + ", ".join(
            f"{n}.telemetry.lcmlog ({counts[n][0]} messages), {n}.ground_truth.lcmlog ({counts[n][1]})"
            for n in plan["runs"]
        ),
        "",
    ]
    return lines, verdicts


def console_table(m):
    """The cases' table for the terminal."""
    table = [f"{'':34s} {'Case 1':>16s} {'Case 2':>16s} {'Case 3':>16s}"]
    for label, a_key, b_key in TABLE_ROWS:
        table.append(
            f"{label.split(':')[0] + ' RMS/peak':34s} "
            + " ".join(f"{m[c][a_key]:7.2f} /{m[c][b_key]:7.2f}" for c in CASES)
        )
    table.append(f"{'opened angle [rad]':34s} " + " ".join(f"{m[c]['opened_angle_rad']:16.3f}" for c in CASES))
    table.append(f"{'lowest tank [J]':34s} " + " ".join(f"{m[c]['tank_min_J']:16.3f}" for c in CASES))
    return table
