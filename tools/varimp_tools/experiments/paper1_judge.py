"""Paper 1's claims (paper1_claims) judged on the door runs' metrics: each claim's comparisons (single runs
against the 2 % floor, courses by their slope) and its outcome, in the registry's ORDER. Pure: metrics and the
plan in, verdicts out."""

from varimp_tools.experiments import stats
from varimp_tools.experiments.paper1_claims import CASES, CLAIMS, NAME, SYNC, ZERO
from varimp_tools.experiments.registry import MUCH, verdict

LABEL = {
    "k_xy_ratio_mean": "mean x-y axis ratio",
    "e_free_rms_mm": "free error RMS",
    "U_free_rms_N": "free control input RMS",
    "e_constrained_first_half_rms_mm": "constrained error RMS over the first half",
    "U_constrained_first_half_rms_N": "constrained control input RMS over the first half",
    "U_constrained_end_N": "constrained control input over the last 20 %",
}


def one(m, key, a, b, unit):
    return stats.single(m[a][key], m[b][key], f"{NAME[a]} {LABEL[key]}", f"{NAME[b]}", unit)


def course(m, case, half, key, unit):
    x, y = m[case][f"{half}_half_t_s"], m[case][f"{half}_half_{key}"]
    return stats.trend(x, y, f"{NAME[case]} {key} over the {half} half", "s", unit)


def judge(m, plan, why):
    """The verdicts in ORDER; why: {claim id: reason text} from the door report's diagnostics. A claim on an invalid
    run is not measured."""
    out = []
    bad = {n for n in m if not m[n].get("valid", True)}

    def add(cid, comps, outcome, runs=CASES, note=""):
        if bad & set(runs):
            out.append(
                verdict(CLAIMS[cid], comps, stats.NOT_MEASURED, f"invalid: {', '.join(sorted(bad & set(runs)))}")
            )
        else:
            out.append(verdict(CLAIMS[cid], comps, outcome, why.get(cid, ""), note))

    _stiffness(m, plan, add)
    _free(m, add)
    _constrained(m, add)
    if "intervention" in m:
        _intervention(m["intervention"], plan, add)
    return out


def _stiffness(m, plan, add):
    """Fig. 4: the cases' stiffness shapes and the tank that lets the full stiffness act."""
    c = one(m, "k_xy_ratio_mean", "case2", "case1", "")
    add("p1.fig4a.case2_more_elongated", [c], c.outcome(+1))
    c = one(m, "k_xy_ratio_mean", "case3", "case2", "")
    add("p1.fig4a.case3_more_isotropic", [c], c.outcome(-1))
    comps = [
        stats.single(m[k]["tank_min_J"], plan["tank_T_low_J"], f"{NAME[k]} lowest tank", "T_l", "J") for k in CASES
    ]
    cut = sum(m[k]["tank_cut_steps"] for k in CASES)
    add(
        "p1.fig4b.full_stiffness_realised",
        comps,
        stats.all_of([c.outcome(+1) for c in comps] + [stats.HOLDS if not cut else stats.FAILS]),
    )


def _free(m, add):
    """Fig. 5, along the arc (free direction): the start and the lowest error and input."""
    comps = [
        stats.single(
            m[k][f"{q}_initial"] * (1e3 if q == "e_f" else 1.0),
            ZERO * m[k][rms],
            f"{NAME[k]} {q} at the start",
            "a quarter of its RMS",
            unit,
        )
        for k in CASES
        for q, rms, unit in (("e_f", "e_free_rms_mm", "mm"), ("U_f", "U_free_rms_N", "N"))
    ]
    add("p1.fig5.free_starts_at_zero", comps, stats.all_of(c.outcome(-1) for c in comps))
    for cid, key, unit in (
        ("p1.fig5.free_error_lowest", "e_free_rms_mm", "mm"),
        ("p1.fig5.free_input_lowest", "U_free_rms_N", "N"),
    ):
        comps = [one(m, key, "case1", o, unit) for o in ("case2", "case3")]
        add(cid, comps, stats.all_of(c.outcome(-1) for c in comps))


def _constrained(m, add):
    """Fig. 5, along the panel (constrained direction): the start, both halves and the end."""
    comps, outcomes = [], []
    for q, scale, unit, rms in (("e_c", 1e3, "mm", "e_constrained_rms_mm"), ("U_c", 1.0, "N", "U_constrained_rms_N")):
        # measurable against the quantity's own size over the opening: at the start both are near zero
        size = m["case1"][rms]
        c21 = stats.single(
            m["case2"][f"{q}_initial"] * scale,
            m["case1"][f"{q}_initial"] * scale,
            f"Case 2 {q} at the start",
            "Case 1",
            unit,
            scale=size,
        )
        c31 = stats.single(
            m["case3"][f"{q}_initial"] * scale,
            m["case1"][f"{q}_initial"] * scale,
            f"Case 3 {q} at the start",
            "Case 1",
            unit,
            scale=size,
        )
        comps += [c21, c31]
        outcomes += [stats.HOLDS if c21.direction() != 0 else stats.NO_DIFF, c31.outcome_within(stats.FLOOR)]
    add("p1.fig5.constrained_initial", comps, stats.all_of(outcomes))
    comps = [course(m, k, "first", "e_c_mm", "mm") for k in CASES]
    add("p1.fig5.constrained_first_half_decreasing", comps, stats.all_of(c.outcome(-1) for c in comps))
    comps = [one(m, "e_constrained_first_half_rms_mm", o, "case1", "mm") for o in ("case2", "case3")]
    add("p1.fig5.constrained_first_half_less", comps, stats.all_of(c.outcome(-1) for c in comps))
    comps = [one(m, "U_constrained_first_half_rms_N", "case2", o, "N") for o in ("case1", "case3")]
    add("p1.fig5.constrained_first_half_input_much_larger", comps, stats.all_of(c.outcome(+1, MUCH) for c in comps))
    comps = [course(m, k, "second", "e_c_mm", "mm") for k in ("case1", "case2")]
    stiff = [course(m, k, "second", "k_c_N_m", "N/m") for k in ("case1", "case2")]
    add(
        "p1.fig5.constrained_second_half_increasing",
        comps + stiff,
        stats.all_of([c.outcome(+1) for c in comps] + [c.outcome(-1) for c in stiff]),
    )
    c = course(m, "case3", "second", "e_c_mm", "mm")
    add("p1.fig5.constrained_second_half_case3_flat", [c], c.outcome_within(MUCH))
    comps = [one(m, "U_constrained_end_N", "case3", o, "N") for o in ("case1", "case2")]
    add("p1.fig5.constrained_end_case3_larger", comps, stats.all_of(c.outcome(+1) for c in comps))


def _intervention(iv, plan, add):
    """Fig. 5c, the intervention run: the stiffness follows the door, the GMR holds, the planner waits."""
    comps = [
        stats.single(
            iv.get("K_vs_angle_rel", float("nan")),
            iv.get("K_vs_time_rel", float("nan")),
            "|K - K_Case1| / |K_Case1| at the same door angle",
            "at the same time",
        ),
        stats.single(iv.get("K_vs_angle_rel", float("nan")), SYNC, "the same at the same angle", "5 %"),
    ]
    add(
        "p1.fig5c.stiffness_follows_the_door",
        comps,
        stats.all_of(c.outcome(-1) for c in comps),
        ("case1", "intervention"),
    )
    still = stats.single(iv["still_in_window_s"], 0.0, "time the hand stood still while held", "none", "s")
    change = stats.single(
        iv["K_change_in_window_N_m"] if iv["still_in_window_s"] > 0 else float("nan"),
        1e-9 * max(iv["K_max_N_m"], 1.0),
        "largest step-to-step change of K then",
        "1e-9 of K",
        "N/m",
    )
    add(
        "p1.fig5c.gmr_stops_while_held",
        [still, change],
        stats.all_of([still.outcome(+1), change.outcome(-1)]),
        ("intervention",),
        note="a property of the controller (the GMR input is held below door.still_speed_m_s): the check "
        "is that the hand did stand still while held, and that the hold took",
    )
    waited = stats.single(iv["paused_s"], 0.0, "time the planner waited", "none", "s")
    short = stats.single(
        abs(iv["opened_angle_rad"] - plan["target_rad"]), 0.0872665, "|opened - target|", "5 deg", "rad"
    )
    add(
        "p1.fig5c.waits_then_completes",
        [waited, short],
        stats.all_of([waited.outcome(+1), short.outcome(-1), stats.HOLDS if iv["done"] else stats.FAILS]),
        ("intervention",),
    )
