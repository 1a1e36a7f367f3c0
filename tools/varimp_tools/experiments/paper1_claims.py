"""Paper 1's claims (Wu, Zhao, Tao, Ajoudani, IEEE RA-L 2021, Section III), each as the paper states it, judged on the
door report's metrics (one deterministic lock-step run per case: single comparisons, measurable beyond the 2 % floor,
experiments/stats.py; the courses over each half of the opening as trends over time). Every number a verdict prints is
one of its comparisons'. The reasons (where a claim does not hold) are the door report's diagnostics (why)."""

from varimp_tools.experiments.registry import MUCH, Claim

_ANY = "any measurable difference"
F4, F5, F5C = "paper 1, Sec. III, Fig. 4", "paper 1, Sec. III, Fig. 5", "paper 1, Sec. III, Fig. 5c"
CASES = ("case1", "case2", "case3")
NAME = {"case1": "Case 1", "case2": "Case 2", "case3": "Case 3"}
ZERO = (
    0.25  # "the same zero value": at the start the free error and input below a quarter of their RMS over the opening
)
CLAIMS = {
    c.id: c
    for c in (
        Claim(
            "p1.fig4a.case2_more_elongated",
            F4,
            "Compared with Case 1, the stiffness ellipses in Case 2 without the LQR process were more elongated",
            "Case 2's mean x-y axis ratio of the applied stiffness along the opening above Case 1's",
            _ANY,
        ),
        Claim(
            "p1.fig4a.case3_more_isotropic",
            F4,
            "The stiffness ellipses in Case 3, which used a constant CDS with the LQR process "
            "demonstrated a more isotropic shape in comparison to those in Case 2",
            "Case 3's mean x-y axis ratio below Case 2's",
            _ANY,
        ),
        Claim(
            "p1.fig4b.full_stiffness_realised",
            F4,
            "the tank energy was above the lower bound (T_l = 0.2 J) in all three cases, which "
            "means that the full stiffness ... was realised",
            "each case's lowest tank energy above T_l, and no step cut",
            _ANY,
        ),
        Claim(
            "p1.fig5.free_starts_at_zero",
            F5,
            "In the free-motion direction, the tracking errors in three cases were initialised by "
            "the same zero value, thus resulted in the same zero force initial values",
            "each case's free error and control input over "
            "the opening's first 0.2 s below a quarter of their RMS over the opening",
            "'zero': below a quarter of the RMS",
        ),
        Claim(
            "p1.fig5.free_error_lowest",
            F5,
            "Case 1 showed less tracking errors and less control input compared with Case 2 and Case "
            "3 along almost the entire path",
            "free error (RMS over the opening): Case 1 below Cases 2 and 3",
            _ANY,
        ),
        Claim(
            "p1.fig5.free_input_lowest",
            F5,
            "Case 1 showed less tracking errors and less control input compared with Case 2 and Case "
            "3 along almost the entire path",
            "free control input (RMS): Case 1 below Cases 2 and 3",
            _ANY,
        ),
        Claim(
            "p1.fig5.constrained_initial",
            F5,
            "Case 2 showed a different initial tracking error and interaction force behavior "
            "compared with Case 1 and Case 3 which were using the same stiffness values at the starting point",
            "at the start of "
            "the opening, the constrained error and control input of Case 2 measurably apart from Case 1's, Case 3's "
            "not",
            _ANY,
        ),
        Claim(
            "p1.fig5.constrained_first_half_decreasing",
            F5,
            "During the door moving to the middle, the tracking error in all three cases were decreasing",
            "|constrained error| falls over the first half in each case (slope over time)",
            _ANY,
        ),
        Claim(
            "p1.fig5.constrained_first_half_less",
            F5,
            "and it was less in Case 2 and Case 3 due to a larger stiffness than that in Case 1",
            "constrained error (RMS over the first half): Cases 2 and 3 below Case 1",
            _ANY,
        ),
        Claim(
            "p1.fig5.constrained_first_half_input_much_larger",
            F5,
            "However, the interaction force in Case 2 was much larger than the other two, which was unnecessary",
            "constrained control input (RMS over the first half): Case 2 at least 20 % above Cases 1 and 3",
            f"'much': at least {100 * MUCH:.0f} %",
        ),
        Claim(
            "p1.fig5.constrained_second_half_increasing",
            F5,
            "When the robot moved the door from the middle to the end, the tracking "
            "error in Case 1 and Case 2 was increasing since the stiffness in that direction was decreasing",
            "over the second half, |constrained error| rises and the stiffness along the panel falls, in Cases 1 and 2",
            _ANY,
        ),
        Claim(
            "p1.fig5.constrained_second_half_case3_flat",
            F5,
            "In Case 3 the tracking error didn't show obvious changes because of the near constant stiffness settings",
            "Case 3's |constrained error| over the second half changes by less than 20 % of its "
            "mean, or not measurably",
            f"'obvious': {100 * MUCH:.0f} %",
        ),
        Claim(
            "p1.fig5.constrained_end_case3_larger",
            F5,
            "however, it resulted in a larger interaction force due to the inconsistency "
            "between stiffness and task geometry in the end",
            "constrained control input over the last 20 % of the opening: Case 3 above Cases 1 and 2",
            _ANY,
        ),
        Claim(
            "p1.fig5c.stiffness_follows_the_door",
            F5C,
            "the online generated impedance parameters were always synchronized with the "
            "task geometry even if external interventions ... were applied",
            "the intervention run's stiffness against the door's "
            "angle closer to Case 1's than against time, and within 5 % of it",
            "'synchronized': within 5 % at the same angle",
        ),
        Claim(
            "p1.fig5c.gmr_stops_while_held",
            F5C,
            "when an external force was applied and the end-effector stopped moving, GMR stopped updating as well",
            "while held, the hand stood still and the stiffness did not change from step to step",
            _ANY,
        ),
        Claim(
            "p1.fig5c.waits_then_completes",
            F5C,
            "When the tracking error reached 0.05 m, the trajectory planner stopped updating",
            "the planner waited (error above 50 mm) and the door then opened to within 5 deg of its target",
            _ANY,
        ),
    )
}
ORDER = list(CLAIMS)
SYNC = 0.05
