"""Paper 1's claims (Wu, Zhao, Tao, Ajoudani, IEEE RA-L 2021, Section III), each as the paper states it, judged on the
door report's metrics (one deterministic lock-step run per case: single comparisons, measurable beyond the 2 % floor,
experiments/stats.py; the courses over each half of the opening as trends over time). Every number a verdict prints is
one of its comparisons'. The reasons (where a claim does not hold) are the door report's diagnostics (why)."""
from varimp_tools.experiments import stats
from varimp_tools.experiments.registry import ANY, MUCH, Claim, verdict

_ANY = "any measurable difference"
F4, F5, F5C = "paper 1, Sec. III, Fig. 4", "paper 1, Sec. III, Fig. 5", "paper 1, Sec. III, Fig. 5c"
CASES = ("case1", "case2", "case3")
NAME = {"case1": "Case 1", "case2": "Case 2", "case3": "Case 3"}
ZERO = 0.25  # "the same zero value": at the start the free error and input below a quarter of their RMS over the opening
CLAIMS = {c.id: c for c in (
    Claim("p1.fig4a.case2_more_elongated", F4, "Compared with Case 1, the stiffness ellipses in Case 2 without the LQR process were "
          "more elongated", "Case 2's mean x-y axis ratio of the applied stiffness along the opening above Case 1's", _ANY),
    Claim("p1.fig4a.case3_more_isotropic", F4, "The stiffness ellipses in Case 3, which used a constant CDS with the LQR process "
          "demonstrated a more isotropic shape in comparison to those in Case 2", "Case 3's mean x-y axis ratio below Case 2's", _ANY),
    Claim("p1.fig4b.full_stiffness_realised", F4, "the tank energy was above the lower bound (T_l = 0.2 J) in all three cases, which "
          "means that the full stiffness ... was realised", "each case's lowest tank energy above T_l, and no step cut", _ANY),
    Claim("p1.fig5.free_starts_at_zero", F5, "In the free-motion direction, the tracking errors in three cases were initialised by "
          "the same zero value, thus resulted in the same zero force initial values", "each case's free error and control input over "
          "the opening's first 0.2 s below a quarter of their RMS over the opening", "'zero': below a quarter of the RMS"),
    Claim("p1.fig5.free_error_lowest", F5, "Case 1 showed less tracking errors and less control input compared with Case 2 and Case "
          "3 along almost the entire path", "free error (RMS over the opening): Case 1 below Cases 2 and 3", _ANY),
    Claim("p1.fig5.free_input_lowest", F5, "Case 1 showed less tracking errors and less control input compared with Case 2 and Case "
          "3 along almost the entire path", "free control input (RMS): Case 1 below Cases 2 and 3", _ANY),
    Claim("p1.fig5.constrained_initial", F5, "Case 2 showed a different initial tracking error and interaction force behavior "
          "compared with Case 1 and Case 3 which were using the same stiffness values at the starting point", "at the start of "
          "the opening, the constrained error and control input of Case 2 measurably apart from Case 1's, Case 3's not", _ANY),
    Claim("p1.fig5.constrained_first_half_decreasing", F5, "During the door moving to the middle, the tracking error in all three "
          "cases were decreasing", "|constrained error| falls over the first half in each case (slope over time)", _ANY),
    Claim("p1.fig5.constrained_first_half_less", F5, "and it was less in Case 2 and Case 3 due to a larger stiffness than that in "
          "Case 1", "constrained error (RMS over the first half): Cases 2 and 3 below Case 1", _ANY),
    Claim("p1.fig5.constrained_first_half_input_much_larger", F5, "However, the interaction force in Case 2 was much larger than the "
          "other two, which was unnecessary", "constrained control input (RMS over the first half): Case 2 at least 20 % above "
          "Cases 1 and 3", f"'much': at least {100 * MUCH:.0f} %"),
    Claim("p1.fig5.constrained_second_half_increasing", F5, "When the robot moved the door from the middle to the end, the tracking "
          "error in Case 1 and Case 2 was increasing since the stiffness in that direction was decreasing", "over the second half, "
          "|constrained error| rises and the stiffness along the panel falls, in Cases 1 and 2", _ANY),
    Claim("p1.fig5.constrained_second_half_case3_flat", F5, "In Case 3 the tracking error didn't show obvious changes because of the "
          "near constant stiffness settings", "Case 3's |constrained error| over the second half changes by less than 20 % of its "
          "mean, or not measurably", f"'obvious': {100 * MUCH:.0f} %"),
    Claim("p1.fig5.constrained_end_case3_larger", F5, "however, it resulted in a larger interaction force due to the inconsistency "
          "between stiffness and task geometry in the end", "constrained control input over the last 20 % of the opening: Case 3 "
          "above Cases 1 and 2", _ANY),
    Claim("p1.fig5c.stiffness_follows_the_door", F5C, "the online generated impedance parameters were always synchronized with the "
          "task geometry even if external interventions ... were applied", "the intervention run's stiffness against the door's "
          "angle closer to Case 1's than against time, and within 5 % of it", "'synchronized': within 5 % at the same angle"),
    Claim("p1.fig5c.gmr_stops_while_held", F5C, "when an external force was applied and the end-effector stopped moving, GMR stopped "
          "updating as well", "while held, the hand stood still and the stiffness did not change from step to step", _ANY),
    Claim("p1.fig5c.waits_then_completes", F5C, "When the tracking error reached 0.05 m, the trajectory planner stopped updating",
          "the planner waited (error above 50 mm) and the door then opened to within 5 deg of its target", _ANY),
)}
ORDER = list(CLAIMS)
SYNC = 0.05


LABEL = {"k_xy_ratio_mean": "mean x-y axis ratio", "e_free_rms_mm": "free error RMS", "U_free_rms_N": "free control input RMS",
         "e_constrained_first_half_rms_mm": "constrained error RMS over the first half",
         "U_constrained_first_half_rms_N": "constrained control input RMS over the first half",
         "U_constrained_end_N": "constrained control input over the last 20 %"}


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
            out.append(verdict(CLAIMS[cid], comps, stats.NOT_MEASURED, f"invalid: {', '.join(sorted(bad & set(runs)))}"))
        else:
            out.append(verdict(CLAIMS[cid], comps, outcome, why.get(cid, ""), note))

    c = one(m, "k_xy_ratio_mean", "case2", "case1", "")
    add("p1.fig4a.case2_more_elongated", [c], c.outcome(+1))
    c = one(m, "k_xy_ratio_mean", "case3", "case2", "")
    add("p1.fig4a.case3_more_isotropic", [c], c.outcome(-1))
    comps = [stats.single(m[k]["tank_min_J"], plan["tank_T_low_J"], f"{NAME[k]} lowest tank", "T_l", "J") for k in CASES]
    cut = sum(m[k]["tank_cut_steps"] for k in CASES)
    add("p1.fig4b.full_stiffness_realised", comps, stats.all_of([c.outcome(+1) for c in comps] + [stats.HOLDS if not cut else stats.FAILS]))
    comps = [stats.single(m[k][f"{q}_initial"] * (1e3 if q == "e_f" else 1.0), ZERO * m[k][rms], f"{NAME[k]} {q} at the start",
                          "a quarter of its RMS", unit) for k in CASES
             for q, rms, unit in (("e_f", "e_free_rms_mm", "mm"), ("U_f", "U_free_rms_N", "N"))]
    add("p1.fig5.free_starts_at_zero", comps, stats.all_of(c.outcome(-1) for c in comps))
    for cid, key, unit in (("p1.fig5.free_error_lowest", "e_free_rms_mm", "mm"), ("p1.fig5.free_input_lowest", "U_free_rms_N", "N")):
        comps = [one(m, key, "case1", o, unit) for o in ("case2", "case3")]
        add(cid, comps, stats.all_of(c.outcome(-1) for c in comps))
    comps, outcomes = [], []
    for q, scale, unit, rms in (("e_c", 1e3, "mm", "e_constrained_rms_mm"), ("U_c", 1.0, "N", "U_constrained_rms_N")):
        # measurable against the quantity's own size over the opening: at the start both are near zero
        size = m["case1"][rms]
        c21 = stats.single(m["case2"][f"{q}_initial"] * scale, m["case1"][f"{q}_initial"] * scale, f"Case 2 {q} at the start", "Case 1",
                           unit, scale=size)
        c31 = stats.single(m["case3"][f"{q}_initial"] * scale, m["case1"][f"{q}_initial"] * scale, f"Case 3 {q} at the start", "Case 1",
                           unit, scale=size)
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
    add("p1.fig5.constrained_second_half_increasing", comps + stiff,
        stats.all_of([c.outcome(+1) for c in comps] + [c.outcome(-1) for c in stiff]))
    c = course(m, "case3", "second", "e_c_mm", "mm")
    add("p1.fig5.constrained_second_half_case3_flat", [c], c.outcome_within(MUCH))
    comps = [one(m, "U_constrained_end_N", "case3", o, "N") for o in ("case1", "case2")]
    add("p1.fig5.constrained_end_case3_larger", comps, stats.all_of(c.outcome(+1) for c in comps))
    if "intervention" not in m:
        return out
    iv = m["intervention"]
    comps = [stats.single(iv.get("K_vs_angle_rel", float("nan")), iv.get("K_vs_time_rel", float("nan")),
                          "|K - K_Case1| / |K_Case1| at the same door angle", "at the same time"),
             stats.single(iv.get("K_vs_angle_rel", float("nan")), SYNC, "the same at the same angle", "5 %")]
    add("p1.fig5c.stiffness_follows_the_door", comps, stats.all_of(c.outcome(-1) for c in comps), ("case1", "intervention"))
    still = stats.single(iv["still_in_window_s"], 0.0, "time the hand stood still while held", "none", "s")
    change = stats.single(iv["K_change_in_window_N_m"] if iv["still_in_window_s"] > 0 else float("nan"),
                          1e-9 * max(iv["K_max_N_m"], 1.0), "largest step-to-step change of K then", "1e-9 of K", "N/m")
    add("p1.fig5c.gmr_stops_while_held", [still, change], stats.all_of([still.outcome(+1), change.outcome(-1)]),
        ("intervention",), note="a property of the controller (the GMR input is held below door.still_speed_m_s): the check "
                                "is that the hand did stand still while held, and that the hold took")
    waited = stats.single(iv["paused_s"], 0.0, "time the planner waited", "none", "s")
    short = stats.single(abs(iv["opened_angle_rad"] - plan["target_rad"]), 0.0872665, "|opened - target|", "5 deg", "rad")
    add("p1.fig5c.waits_then_completes", [waited, short],
        stats.all_of([waited.outcome(+1), short.outcome(-1), stats.HOLDS if iv["done"] else stats.FAILS]), ("intervention",))
    return out
