"""Paper 2's claims (Xing, Burdet, Si, Yang, Li, IEEE T-RO 2023), each as the paper states it, judged on the rows of a
report's metrics.json (experiments/paper2_samples.py): paired comparisons of subjects (or of a single subject's
trials) and trends over the disturbance levels (experiments/stats.py). Which E: the field experiments' against the
target the subjects tracked, carving's and grinding's the path error to the reference shape (ERROR_KEY)."""

from varimp_tools.experiments.registry import MUCH, MUCH_POINTS, Claim

ERROR_KEY = {"carving": "E_path", "grinding": "E_path"}
ERROR_WORDS = {
    "E": "e = x - x_h, the moving target the subject tracks",
    "E_path": "e = the distance to the reference shape",
}

_ANY = "any measurable difference"
_MUCH = f"at least {100 * MUCH:.0f} %: a fifth is what a reader of the paper's bar plots calls large"
VA, VB, VD = "paper 2, Sec. V-A, Fig. 4", "paper 2, Sec. V-B, Fig. 5", "paper 2, Sec. V-D, Fig. 7"
VC, VII, VIA, VIB, VIC = (
    "paper 2, Sec. V-C, Fig. 6",
    "paper 2, Sec. VII",
    "paper 2, Sec. VI-A, Fig. 9",
    "paper 2, Sec. VI-B, Fig. 10",
    "paper 2, Sec. VI-C, Fig. 11",
)
LEARN_VA = (
    "the proposed impedance learning controller yields better tracking performance while decreasing the effort to "
    "drive the robot"
)
LEARN_VB = (
    "the proposed impedance learning method reduces the tracking error (Fig. 5c) and minimizes the effort to drive "
    "the robot (Fig. 5d)"
)
CLAIMS = {
    c.id: c
    for c in (
        Claim("p2.VA.E_learning_lowest", VA, LEARN_VA, "learning's E below control off's and velocity-based's", _ANY),
        Claim(
            "p2.VA.J_learning_lowest",
            VA,
            LEARN_VA,
            "learning's J (eq. 25) below control off's and velocity-based's",
            _ANY,
        ),
        Claim(
            "p2.VA.E_velocity_improves",
            VA,
            "Although the velocity-based impedance adaptation improves the tracking performance, "
            "there is still tracking error",
            "velocity-based's E below control off's",
            _ANY,
        ),
        Claim(
            "p2.VA.d_hat_well_identified",
            VA,
            "Fig. 4b indeed shows that the disturbance d^ is well identified",
            "|d^ - d| / |d| over the second half of the task window below 25 %",
            "'well': at most a quarter left unexplained",
        ),
        Claim("p2.VB.E_learning_lowest", VB, LEARN_VB, "learning's E below control off's and velocity-based's", _ANY),
        Claim(
            "p2.VB.J_learning_lowest",
            VB,
            LEARN_VB,
            "learning's J (eq. 27) below control off's and velocity-based's",
            _ANY,
        ),
        Claim(
            "p2.VB.E_velocity_partly",
            VB,
            "the disturbance has a significant effect on tracking performance relative to the "
            "reference trajectory ... which is partly addressed by the velocity-based adaptation",
            "velocity-based's E below control off's",
            _ANY,
        ),
        Claim(
            "p2.VB.d_hat_converges",
            VB,
            "the disturbance learned by iterative impedance learning laws in eq. (21) converges to the actual values",
            "|d^ - d| / |d| over the last iteration below the first iteration's",
            _ANY,
        ),
        Claim(
            "p2.VD.learning_outperforms_velocity",
            VD,
            "the proposed control with impedance learning outperforms the velocity-based "
            "control in improving the tracking performance and minimizing effort for both non-repetitive and "
            "repetitive tasks",
            "learning's E and J below velocity-based's",
            _ANY,
        ),
        Claim(
            "p2.VC.no_obvious_E_advantage_at_small",
            VC,
            "impedance learning does not offer an obvious advantage over the "
            "velocity-based method to reduce the tracking error for an environmental disturbance of small amplitude",
            "at L1, learning's P_E minus velocity-based's (paired by trial) not measurably 20 points or more",
            f"'obvious': {MUCH_POINTS:.0f} points",
        ),
        Claim(
            "p2.VC.E_benefit_grows",
            VC,
            "in both the non-repetitive and repetitive tasks, the tracking performance benefits increase "
            "with the disturbance level",
            "learning's P_E rises with the level (slope over the levels' trials)",
            _ANY,
        ),
        Claim(
            "p2.VC.no_gain_above_L3",
            VC,
            "no further improvement over L = 3 is observed in Fig. 6b",
            "learning's P_E over L3-L5 does not measurably rise",
            "'no further improvement': no measurable rise",
        ),
        Claim(
            "p2.VC.effort_reduction_grows",
            VC,
            "the effort reduction with both the velocity-based and impedance learning control "
            "increases with the disturbance level",
            "velocity-based's and learning's P_F rise with the level",
            _ANY,
        ),
        Claim(
            "p2.VC.learning_benefit_larger",
            VC,
            "However the benefits of the impedance learning approach are larger compared to the "
            "velocity-based approach",
            "learning's P_F above velocity-based's, paired by level and trial",
            _ANY,
        ),
        Claim(
            "p2.VII.advantage_grows",
            VII,
            "The larger the disturbance, the more obvious the advantage of the proposed strategy",
            "learning's P_E and P_F minus velocity-based's rise with the level",
            _ANY,
        ),
        Claim(
            "p2.VIA.velocity_lowers_slightly",
            VIA,
            "Both the path error and driving effort in the last trial are lowered slightly "
            "using the velocity-based control",
            "velocity-based's E_path and J below control off's (every trial: a practised "
            "subject's last trial differs from the others only in its timing)",
            "'slightly': any measurable reduction",
        ),
        Claim(
            "p2.VIA.learning_reduces_more",
            VIA,
            "and reduced more using impedance learning",
            "learning's E_path and J below velocity-based's",
            _ANY,
        ),
        Claim(
            "p2.VIB.velocity_slight_improvement",
            VIB,
            "We see that the velocity-based method yields a slight improvement",
            "velocity-based's E_path below control off's",
            "'slight': any measurable reduction",
        ),
        Claim(
            "p2.VIB.velocity_no_gain_over_iterations",
            VIB,
            "but performance does not improve over the iterations",
            "velocity-based's last-iteration E_path not measurably below its first's",
            "'does not improve': no measurable fall",
        ),
        Claim(
            "p2.VIB.learning_first_iteration_similar",
            VIB,
            "With iterative impedance learning, the first iteration similarly deviates from the desired path",
            "learning's first-iteration E_path within 20 % of control off's first iteration",
            "'similarly': within a fifth",
        ),
        Claim(
            "p2.VIB.learning_approaches_each_iteration",
            VIB,
            "but the movement approaches it more with each iteration",
            "learning's E_path falls over the iterations (slope over every pass of every trial) and the last below "
            "the first",
            _ANY,
        ),
        Claim(
            "p2.VIB.learning_clear_decrease",
            VIB,
            "impedance learning results in a clear decrease in both path error and the driving effort",
            "learning's E_path and J at least 20 % below control off's and velocity-based's",
            "'clear': " + _MUCH,
        ),
        Claim(
            "p2.VIC.velocity_reduces",
            VIC,
            "the velocity-based adaptation algorithm reduces the tracking error and effort relative to "
            "control off in two tasks",
            "velocity-based's E_path and J below control off's",
            _ANY,
        ),
        Claim(
            "p2.VIC.learning_reduces_more",
            VIC,
            "By comparison, the proposed impedance method reduces them more, exhibiting less "
            "error and effort than with velocity-based control",
            "learning's E_path and J below velocity-based's",
            _ANY,
        ),
    )
}
# the claims each experiment's report judges
BY_EXPERIMENT = {
    "field_nonrep": [
        "p2.VA.E_learning_lowest",
        "p2.VA.J_learning_lowest",
        "p2.VA.E_velocity_improves",
        "p2.VA.d_hat_well_identified",
        "p2.VD.learning_outperforms_velocity",
    ],
    "field_rep": [
        "p2.VB.E_learning_lowest",
        "p2.VB.J_learning_lowest",
        "p2.VB.E_velocity_partly",
        "p2.VB.d_hat_converges",
        "p2.VD.learning_outperforms_velocity",
    ],
    "levels_nonrep": [
        "p2.VC.no_obvious_E_advantage_at_small",
        "p2.VC.E_benefit_grows",
        "p2.VC.effort_reduction_grows",
        "p2.VC.learning_benefit_larger",
        "p2.VII.advantage_grows",
    ],
    "levels_rep": [
        "p2.VC.no_obvious_E_advantage_at_small",
        "p2.VC.E_benefit_grows",
        "p2.VC.no_gain_above_L3",
        "p2.VC.effort_reduction_grows",
        "p2.VC.learning_benefit_larger",
        "p2.VII.advantage_grows",
    ],
    "carving": [
        "p2.VIA.velocity_lowers_slightly",
        "p2.VIA.learning_reduces_more",
        "p2.VIC.velocity_reduces",
        "p2.VIC.learning_reduces_more",
    ],
    "grinding": [
        "p2.VIB.velocity_slight_improvement",
        "p2.VIB.velocity_no_gain_over_iterations",
        "p2.VIB.learning_first_iteration_similar",
        "p2.VIB.learning_approaches_each_iteration",
        "p2.VIB.learning_clear_decrease",
        "p2.VIC.velocity_reduces",
        "p2.VIC.learning_reduces_more",
    ],
}
