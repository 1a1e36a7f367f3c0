"""The claims registries (tools/varimp_tools/experiments/paper1_claims.py, paper2_claims.py, paper2_judge.py) on
synthetic metrics: every claim of every experiment present with its id, the paper's words and one of the four
outcomes; crafted data that makes claims hold, fail, show no measurable difference or go unmeasured; subjects as the
samples, paired across conditions; and the printed numbers those of the comparisons judged."""

import numpy as np
import pytest

from varimp_tools.experiments import paper1_claims, paper2_claims, paper2_judge, registry, stats
from varimp_tools.experiments.guided_report import work_table

OUTCOMES = {stats.HOLDS, stats.FAILS, stats.NO_DIFF, stats.NOT_MEASURED}


def row(law, E, J, trial, level=None, subject=1, **kw):
    r = {
        "valid": True,
        "law": law,
        "level": level,
        "subject": subject,
        "trial": trial,
        "E": E,
        "E_path": E / 2,
        "J": J,
        "K_h_N_m": 300.0,
        "F_net_mean_N": {"off": 3.0, "velocity": 4.0, "adaptive": 1.5, "ilc": 1.5}[law],
        "d_mean_N": 3.0,
        "rms_err_mm": 10 * E,
        "W_h_drive_J": J,
        "W_h_brake_J": 0.0,
        "W_env_J": 0.1,
        "W_law_J": 0.0,
        "W_dhat_J": 0.0,
        "d_hat_lag_s": 0.1,
        "d_fit_rel_err": 0.5,
        "d_hat_rel_err": 0.1,
        "E_pass": [E * 1.2, E],
        "E_path_pass": [E * 0.6, E / 2],
        "d_hat_rel_err_pass": [0.6, 0.3],
    }
    r.update(kw)
    return r


def subjects(E, J, n=4, level=None, learn="adaptive", jitter=0.05):
    """n subjects x 2 trials; subject s scales every law's values by (1 + jitter s): paired samples."""
    return [
        row(law, E[law] * (1 + jitter * s) * (1 + 0.01 * t), J[law] * (1 + jitter * s), t, level, s)
        for law in ("off", "velocity", learn)
        for s in range(1, n + 1)
        for t in range(2)
    ]


def verdicts(experiment, rows, learn="adaptive", levels=()):
    return {v.claim.id: v for v in paper2_judge.judge(experiment, rows, ["off", "velocity", learn], levels)}


def test_the_registry_is_complete_and_each_claim_quotes_the_paper():
    ids = [cid for cids in paper2_claims.BY_EXPERIMENT.values() for cid in cids]
    assert set(ids) == set(paper2_claims.CLAIMS)  # every claim is judged by some experiment, none is unknown
    for c in (*paper2_claims.CLAIMS.values(), *paper1_claims.CLAIMS.values()):
        assert (
            c.id.startswith(("p1.", "p2."))
            and c.paper.startswith("paper")
            and len(c.words) > 20
            and c.test
            and c.effect
        )


def test_paper2_claims_hold_fail_and_no_difference():
    rows = subjects({"off": 0.08, "velocity": 0.06, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.15, "adaptive": 0.1})
    v = verdicts("field_nonrep", rows)
    assert set(v) == set(paper2_claims.BY_EXPERIMENT["field_nonrep"]) and all(x.outcome in OUTCOMES for x in v.values())
    assert v["p2.VA.E_learning_lowest"].outcome == stats.HOLDS and v["p2.VA.J_learning_lowest"].outcome == stats.HOLDS
    assert (
        v["p2.VA.E_velocity_improves"].outcome == stats.HOLDS
        and v["p2.VA.d_hat_well_identified"].outcome == stats.HOLDS
    )
    # learning's J above control off's: fails, and the reason reads the work budget off the rows
    rows = subjects({"off": 0.08, "velocity": 0.06, "adaptive": 0.03}, {"off": 0.15, "velocity": 0.3, "adaptive": 0.3})
    j = verdicts("field_nonrep", rows)["p2.VA.J_learning_lowest"]
    assert (
        j.outcome == stats.FAILS
        and "human driving 0.338 / 0.169 J" in j.why
        and j.why.startswith("against control off")
    )
    # learning's E 0.5 % below control off's in every subject: inside the 2 % floor
    rows = subjects({"off": 0.08, "velocity": 0.1, "adaptive": 0.0796}, {"off": 0.2, "velocity": 0.3, "adaptive": 0.1})
    e = verdicts("field_nonrep", rows)["p2.VA.E_learning_lowest"]
    assert e.outcome == stats.NO_DIFF and "|d + u| averages 1.50 N under impedance learning (adaptive)" in e.why


def test_subjects_are_the_samples_and_they_are_paired():
    """4 subjects far apart, learning 15 % below control off in each: paired over the subjects it holds; as independent
    samples the subjects' spread would hide it."""
    rows = []
    for s, base in ((1, 0.04), (2, 0.12), (3, 0.07), (4, 0.10)):
        for t in range(5):
            rows += [
                row(law, base * f, 0.2, t, subject=s)
                for law, f in (("off", 1.0), ("velocity", 1.5), ("adaptive", 0.85))
            ]
    (c,) = [
        c for c in verdicts("field_nonrep", rows)["p2.VA.E_learning_lowest"].comparisons if "control off" in c.b_name
    ]
    assert (
        c.kind == "paired" and c.n == 4 and c.a == pytest.approx((0.034, 0.102, 0.0595, 0.085))
    )  # one sample per subject
    assert c.outcome(-1) == stats.HOLDS
    assert stats.independent(c.a, c.b, "a", "b").outcome(-1) == stats.NO_DIFF


def test_invalid_runs_do_not_count_and_a_missing_law_is_not_measured():
    rows = subjects({"off": 0.08, "velocity": 0.06, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.15, "adaptive": 0.1})
    rows.append(row("adaptive", 5.0, 5.0, 9, valid=False))
    rows.append(row("adaptive", 5.0, 5.0, 8, unpractised=True))  # the unpractised operator's runs are no sample
    assert verdicts("field_nonrep", rows)["p2.VA.E_learning_lowest"].outcome == stats.HOLDS
    for r in rows:
        if r["law"] == "off":
            r["valid"] = False
    v = verdicts("field_nonrep", rows)
    assert (
        v["p2.VA.E_learning_lowest"].outcome == stats.NOT_MEASURED
        and v["p2.VA.E_velocity_improves"].outcome == stats.NOT_MEASURED
    )


def level_rows(E_of, J_of, learn="adaptive", trials=5):
    """One subject, 5 levels x trials: E_of(law, L, t), J_of(law, L, t)."""
    return [
        row(law, E_of(law, L, t), J_of(law, L, t), t, L)
        for L in (1, 2, 3, 4, 5)
        for law in ("off", "velocity", learn)
        for t in range(trials)
    ]


def test_level_claims_trends_and_no_obvious_advantage():
    # control off's E grows with L; learning removes a growing share of it, velocity-based a small constant share
    E = lambda law, L, t: 0.01 * L * {"off": 1.0, "velocity": 0.9, "adaptive": 1.0 - 0.15 * L}[law] * (1 + 0.01 * t)
    J = lambda law, L, t: (
        0.1 * L * {"off": 1.0, "velocity": 1.0 - 0.05 * L, "adaptive": 1.0 - 0.1 * L}[law] * (1 + 0.02 * t)
    )
    v = verdicts("levels_nonrep", level_rows(E, J), levels=(1, 2, 3, 4, 5))
    assert set(v) == set(paper2_claims.BY_EXPERIMENT["levels_nonrep"])
    assert v["p2.VC.no_obvious_E_advantage_at_small"].outcome == stats.HOLDS  # L1: 15 points against velocity's 10
    assert v["p2.VC.E_benefit_grows"].outcome == stats.HOLDS
    assert (
        v["p2.VC.effort_reduction_grows"].outcome == stats.HOLDS
        and v["p2.VC.learning_benefit_larger"].outcome == stats.HOLDS
    )
    assert v["p2.VII.advantage_grows"].outcome == stats.HOLDS
    (slope,) = v["p2.VC.E_benefit_grows"].comparisons
    assert (
        slope.kind == "trend" and slope.n == 25 and slope.estimate == pytest.approx(15.0, rel=1e-6)
    )  # points per level
    # a learning that helps as much at every level: no rise
    E2 = lambda law, L, t: 0.01 * L * {"off": 1.0, "velocity": 0.9, "adaptive": 0.5}[law] * (1 + 0.01 * t)
    v = verdicts("levels_nonrep", level_rows(E2, J), levels=(1, 2, 3, 4, 5))
    assert v["p2.VC.E_benefit_grows"].outcome == stats.NO_DIFF
    assert v["p2.VC.no_obvious_E_advantage_at_small"].outcome == stats.FAILS  # 50 points against 10: obvious


def test_grinding_iteration_claims():
    rows = subjects(
        {"off": 0.02, "velocity": 0.019, "ilc": 0.01}, {"off": 0.3, "velocity": 0.35, "ilc": 0.1}, learn="ilc"
    )
    for r in rows:
        e = r["E_path"]
        r["E_path_pass"] = {"off": [e, e, e, e], "velocity": [e, e * 1.001, e, e], "ilc": [0.0105, 0.008, 0.006, e]}[
            r["law"]
        ]
    v = verdicts("grinding", rows, learn="ilc")
    assert v["p2.VIB.velocity_no_gain_over_iterations"].outcome == stats.HOLDS
    assert v["p2.VIB.learning_first_iteration_similar"].outcome == stats.HOLDS  # 0.0105 vs off's 0.01-0.0115
    assert v["p2.VIB.learning_approaches_each_iteration"].outcome == stats.HOLDS
    assert (
        v["p2.VIB.learning_clear_decrease"].outcome == stats.HOLDS
        and v["p2.VIB.velocity_slight_improvement"].outcome == stats.HOLDS
    )
    assert v["p2.VIC.velocity_reduces"].outcome == stats.FAILS  # velocity's J is above control off's


def test_a_verdict_prints_its_comparisons_and_records_them():
    rows = subjects({"off": 0.08, "velocity": 0.06, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.15, "adaptive": 0.1})
    for v in verdicts("field_nonrep", rows).values():
        rec = v.record()
        assert rec["numbers"] == "; ".join(c.text() for c in v.comparisons)
        assert [c["a_samples"] for c in rec["comparisons"]] == [list(c.a) for c in v.comparisons]
        assert set(rec) >= {
            "id",
            "paper",
            "words",
            "claim",
            "effect_implied",
            "verdict",
            "numbers",
            "comparisons",
            "why",
        }
        line = registry.render(rec)
        assert line.startswith(f"- **{rec['verdict']}** `{rec['id']}`") and rec["numbers"] in line


def door_metrics(**case3):
    """Single door runs: Case 1 lowest free error and input, Case 2 more elongated and larger first-half input."""
    t1, t2 = list(np.linspace(1.0, 5.0, 41)), list(np.linspace(5.0, 10.0, 51))
    base = {
        "valid": True,
        "e_free_rms_mm": 1.0,
        "U_free_rms_N": 0.2,
        "U_free_mean_N": 0.18,
        "F_free_rms_N": 0.2,
        "k_f_mean_N_m": 900.0,
        "d_f_mean_Ns_m": 40.0,
        "v_f_rms_m_s": 0.03,
        "lag_free_rms_mm": 1.3,
        "coupled_free_rms_mm": 0.4,
        "predicted_free_rms_mm": 1.4,
        "U_constrained_first_half_rms_N": 10.0,
        "U_constrained_peak_N": 24.0,
        "U_constrained_peak_pct": 50.0,
        "k_c_at_U_peak_N_m": 900.0,
        "k_c_peak_N_m": 1000.0,
        "e_constrained_first_half_rms_mm": 20.0,
        "k_c_first_half_N_m": 800.0,
        "plan_off_arc_first_half_rms_mm": 6.0,
        "e_constrained_peak_mm": 27.0,
        "U_constrained_end_N": 24.0,
        "k_c_end_N_m": 890.0,
        "e_constrained_end_mm": 27.0,
        "tank_cut_steps": 0,
        "tank_min_J": 0.9,
        "paused_s": 0.0,
        "done": True,
        "opened_angle_rad": 1.05,
        "e_free_peak_mm": 2.0,
        "still_in_window_s": 0.0,
        "K_change_in_window_N_m": float("nan"),
        "K_max_N_m": 1000.0,
        "k_xy_ratio_mean": 1.2,
        "e_c_initial": 1e-3,
        "e_f_initial": 1e-5,
        "U_c_initial": 1.0,
        "U_f_initial": 0.001,
        "e_constrained_rms_mm": 15.0,
        "U_constrained_rms_N": 12.0,
        "first_half_t_s": t1,
        "first_half_e_c_mm": [30 - 2 * t for t in t1],
        "first_half_k_c_N_m": [800.0] * 41,
        "second_half_t_s": t2,
        "second_half_e_c_mm": [10 + 2 * t for t in t2],
        "second_half_k_c_N_m": [900 - 10 * t for t in t2],
    }
    m = {
        "case1": dict(base),
        "case2": {
            **base,
            "e_free_rms_mm": 1.5,
            "U_free_rms_N": 0.3,
            "U_constrained_first_half_rms_N": 13.0,
            "k_xy_ratio_mean": 1.6,
            "e_constrained_first_half_rms_mm": 15.0,
            "e_c_initial": 5e-3,
            "U_c_initial": 5.0,
        },
        "case3": {
            **base,
            "e_free_rms_mm": 2.0,
            "U_free_rms_N": 0.25,
            "e_constrained_first_half_rms_mm": 16.0,
            "k_xy_ratio_mean": 1.3,
            "second_half_e_c_mm": [20.0 + 0.01 * t for t in t2],
            "U_constrained_end_N": 30.0,
            **case3,
        },
        "intervention": {
            **base,
            "paused_s": 1.9,
            "still_in_window_s": 1.1,
            "K_change_in_window_N_m": 0.0,
            "K_vs_angle_rel": 0.01,
            "K_vs_time_rel": 0.2,
        },
    }
    plan = {
        "door_friction_Nm": 0.05,
        "radius_m": 0.3,
        "cds_xy_ratio_span": [1.2, 1.6],
        "tank_T0_J": 1.0,
        "tank_T_low_J": 0.2,
        "intervention": [15.0, 4.0, 6.0],
        "still_speed_m_s": 0.005,
        "max_error_m": 0.05,
        "target_rad": 1.0472,
    }
    return m, plan


def test_door_claims_outcomes_and_invalid_runs():
    from varimp_tools.experiments.door_report import door_claims

    m, plan = door_metrics()
    got = {c["id"]: c["verdict"] for c in door_claims(m, plan)}
    assert list(got) == paper1_claims.ORDER and set(got.values()) <= OUTCOMES
    assert all(v == stats.HOLDS for k, v in got.items()), {k: v for k, v in got.items() if v != stats.HOLDS}
    m2, _ = door_metrics(U_constrained_end_N=20.0)
    m2["case3"]["tank_cut_steps"] = 7
    m2["case2"]["U_constrained_first_half_rms_N"] = 11.0  # +10 %: larger, not much larger
    c = {x["id"]: x for x in door_claims(m2, plan)}
    assert c["p1.fig5.constrained_end_case3_larger"]["verdict"] == stats.FAILS
    assert (
        c["p1.fig4b.full_stiffness_realised"]["verdict"] == stats.FAILS
        and "in 7 steps" in c["p1.fig4b.full_stiffness_realised"]["why"]
    )
    assert c["p1.fig5.constrained_first_half_input_much_larger"]["verdict"] == stats.FAILS
    m2["intervention"]["still_in_window_s"] = 0.0
    assert {x["id"]: x["verdict"] for x in door_claims(m2, plan)}["p1.fig5c.gmr_stops_while_held"] != stats.HOLDS
    m2["case2"]["valid"] = False
    c = {x["id"]: x for x in door_claims(m2, plan)}
    assert (
        c["p1.fig5.free_error_lowest"]["verdict"] == stats.NOT_MEASURED
        and c["p1.fig5.free_error_lowest"]["why"] == "invalid: case2"
    )
    assert c["p1.fig5c.waits_then_completes"]["verdict"] == stats.HOLDS  # the intervention run is valid


def test_work_table_says_dash_not_nan():
    rows = [row(law, 0.05, 0.2, t, 5) for law in ("off", "velocity", "adaptive") for t in range(3)]
    for r in rows:
        if r["law"] == "off":
            r["valid"] = False
    table = "\n".join(work_table(rows, ["off", "velocity", "adaptive"], [5]))
    assert "| 5 | control off | - | - | - | - | - | - |" in table and "nan" not in table.lower()
    assert (
        stats.num(float("nan")) == "-" and stats.num(float("inf"), ".1f") == "-" and stats.num(-1.25, "+.1f") == "-1.2"
    )
