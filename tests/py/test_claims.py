"""Verdicts (tools/varimp_tools/claims.py and paper 2's claims in guided_experiment.py) on synthetic metrics:
each claim's three outcomes, holds, does not hold and no measurable difference, and a reason built from the
numbers where it does not hold."""
from varimp_tools import claims
from varimp_tools.guided_experiment import paper2_claims, work_table


def test_compare_three_outcomes():
    assert claims.compare(1.0, 2.0) == claims.HOLDS
    assert claims.compare(2.0, 1.0) == claims.FAILS
    assert claims.compare(1.0, 1.01) == claims.NO_DIFF          # within 2 %
    # with trials: a 10 % lower mean inside a spread of +-30 % cannot be told apart
    a, b = [0.6, 1.2, 0.9, 0.9], [1.3, 0.7, 1.0, 1.0]
    assert claims.compare(a, b) == claims.NO_DIFF
    assert claims.compare([0.89, 0.9, 0.91], [0.99, 1.0, 1.01]) == claims.HOLDS
    assert claims.compare(float("nan"), 1.0) == claims.NO_DIFF


def test_lowest_highest_and_all_of():
    assert claims.lowest(1.0, [2.0, 3.0]) == claims.HOLDS
    assert claims.lowest(1.0, [2.0, 0.5]) == claims.FAILS
    assert claims.lowest(1.0, [2.0, 1.005]) == claims.NO_DIFF
    assert claims.highest(3.0, [2.0, 1.0]) == claims.HOLDS and claims.highest(1.0, [2.0]) == claims.FAILS
    assert claims.all_of([claims.HOLDS, claims.NO_DIFF]) == claims.NO_DIFF
    assert claims.all_of([claims.NO_DIFF, claims.FAILS]) == claims.FAILS
    assert claims.all_of([claims.HOLDS, claims.HOLDS]) == claims.HOLDS


def row(law, E, J, trial, level=None, **kw):
    r = {"valid": True, "law": law, "level": level, "subject": 1, "trial": trial, "E": E, "J": J, "K_h_N_m": 300.0,
         "F_net_mean_N": {"off": 3.0, "velocity": 4.0, "adaptive": 1.5, "ilc": 1.5}[law], "d_mean_N": 3.0, "rms_err_mm": 10 * E,
         "W_h_drive_J": J, "W_h_brake_J": 0.0, "W_env_J": 0.1, "W_law_J": 0.0, "W_dhat_J": 0.0, "d_hat_lag_s": 0.1}
    r.update(kw)
    return r


def rows_of(E, J, trials=3, level=None, spread=0.0):
    return [row(law, E[law] * (1 + spread * (t - 1)), J[law] * (1 + spread * (t - 1)), t, level)
            for law in E for t in range(trials)]


LAWS = ["off", "velocity", "adaptive"]


def test_paper2_claims_hold_fail_and_no_difference():
    holds = paper2_claims(rows_of({"off": 0.08, "velocity": 0.1, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.3, "adaptive": 0.1}),
                          LAWS, [], False)
    assert [c["verdict"] for c in holds] == [claims.HOLDS, claims.HOLDS] and all(c["why"] == "" for c in holds)
    fails = paper2_claims(rows_of({"off": 0.08, "velocity": 0.1, "adaptive": 0.03}, {"off": 0.15, "velocity": 0.3, "adaptive": 0.3}),
                          LAWS, [], False)
    assert fails[1]["verdict"] == claims.FAILS
    # the reason reads the work budget off the rows: J and the human's driving for both laws
    assert "control off: J 0.150 J vs learning 0.300 J" in fails[1]["why"] and "human driving 0.150 / 0.300 J" in fails[1]["why"]
    same = paper2_claims(rows_of({"off": 0.08, "velocity": 0.1, "adaptive": 0.0795}, {"off": 0.2, "velocity": 0.3, "adaptive": 0.1}),
                         LAWS, [], False)
    assert same[0]["verdict"] == claims.NO_DIFF
    assert "|d + u| averages 3.00 N under control off and 1.50 N with learning" in same[0]["why"]
    assert "yields to by 10.0 / 5.0 mm" in same[0]["why"]
    # 0.0795 vs 0.08 over 3 identical trials: 0.0005 below, against the 2 % of 0.08 = 0.0016
    assert ("learning 0.0005 m s below control off, the smallest measurable difference 0.0016 m s (the larger of 2 % of "
            "the larger mean, 0.0016 m s, and twice the standard error of the difference over 3 and 3 samples, 0 m s)") in same[0]["why"]


def test_the_margin_names_the_bound_that_applies():
    # spread trials, 1.0 vs 1.1 with s.d. sqrt(0.02 / 3) over 4 trials each: twice the standard error of the
    # difference, 2 sqrt(2 x 0.02 / 3 / 4) = 0.1155, is the larger bound (2 % of 1.1 = 0.022), and 0.1 is inside it
    a, b = [0.9, 1.0, 1.0, 1.1], [1.0, 1.1, 1.1, 1.2]
    assert claims.margin(a, b, " J", ("a", "b")) == (
        "a 0.1 J below b, the smallest measurable difference 0.1155 J (the larger of 2 % of the larger mean, 0.022 J, "
        "and twice the standard error of the difference over 4 and 4 samples, 0.1155 J)")
    assert claims.compare(a, b) == claims.NO_DIFF


def test_subjects_are_the_samples_not_their_repeated_trials():
    # 2 subjects x 5 identical trials: learning 15 % below control off in each subject, inside the subjects' spread.
    # Per subject: no measurable difference; the 10 runs pooled as if independent would say it holds.
    rows = []
    for s, base in ((1, 0.08), (2, 0.10)):
        for t in range(5):
            for law, f in (("off", 1.0), ("velocity", 1.5), ("adaptive", 0.85)):
                rows.append({**row(law, base * f, 0.2, t), "subject": s})
    assert paper2_claims(rows, LAWS, [], False)[0]["verdict"] == claims.NO_DIFF
    pooled = {law: [r["E"] for r in rows if r["law"] == law] for law in ("off", "adaptive")}
    assert len(pooled["off"]) == 10 and claims.compare(pooled["adaptive"], pooled["off"]) == claims.HOLDS


def test_invalid_runs_do_not_count():
    rows = rows_of({"off": 0.08, "velocity": 0.1, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.3, "adaptive": 0.1})
    rows.append(row("adaptive", 5.0, 5.0, 9, valid=False))
    assert [c["verdict"] for c in paper2_claims(rows, LAWS, [], False)] == [claims.HOLDS, claims.HOLDS]


def test_level_claims_need_every_level():
    rows = []
    for L in (1, 2, 3, 4, 5):
        J_learn = 0.1 if L != 2 else 0.4   # learning loses at level 2
        rows += rows_of({"off": 0.08, "velocity": 0.1, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.3, "adaptive": J_learn}, level=L)
    c = paper2_claims(rows, LAWS, [1, 2, 3, 4, 5], False)
    assert c[0]["verdict"] == claims.FAILS and c[0]["why"].startswith("at L2: ") and "at L1" not in c[0]["why"]
    assert "P_F learning L1 50, L2 -100, L3 50" in c[0]["numbers"]
    assert c[1]["verdict"] == claims.HOLDS


def door_metrics(**case3):
    base = {"valid": True, "e_free_rms_mm": 1.0, "F_free_rms_N": 0.2, "F_free_mean_N": 0.17, "k_f_mean_N_m": 900.0,
            "U_free_rms_N": 0.2, "U_free_mean_N": 0.18, "d_f_mean_Ns_m": 40.0, "v_f_rms_m_s": 0.03, "lag_free_rms_mm": 1.3,
            "coupled_free_rms_mm": 0.4, "predicted_free_rms_mm": 1.4, "U_constrained_first_half_rms_N": 15.0,
            "U_constrained_peak_N": 24.0, "U_constrained_peak_pct": 50.0, "k_c_at_U_peak_N_m": 900.0,
            "F_constrained_peak_N": 24.0, "k_c_peak_N_m": 1000.0, "e_constrained_first_half_rms_mm": 20.0,
            "F_constrained_first_half_rms_N": 15.0, "k_c_first_half_N_m": 800.0, "plan_off_arc_first_half_rms_mm": 6.0, "F_constrained_peak_pct": 50.0, "k_c_at_F_peak_N_m": 900.0, "e_constrained_peak_mm": 27.0, "U_constrained_end_N": 24.0,
            "k_c_end_N_m": 890.0, "e_constrained_end_mm": 27.0, "tank_cut_steps": 0, "tank_min_J": 0.9, "paused_s": 0.0,
            "done": True, "final_angle_rad": 1.05, "opened_angle_rad": 1.05, "e_free_peak_mm": 2.0, "still_in_window_s": 0.0,
            "K_change_in_window_N_m": float("nan"), "K_max_N_m": 1000.0}
    m = {"case1": dict(base), "case2": {**base, "e_free_rms_mm": 1.5, "U_constrained_first_half_rms_N": 17.0,
                                         "e_constrained_first_half_rms_mm": 15.0},
         "case3": {**base, "e_free_rms_mm": 2.0, "e_constrained_first_half_rms_mm": 16.0, **case3},
         "intervention": {**base, "paused_s": 1.9, "still_in_window_s": 1.1, "K_change_in_window_N_m": 0.0}}
    plan = {"door_friction_Nm": 0.05, "radius_m": 0.3, "cds_xy_ratio_span": [1.2, 1.6], "tank_T0_J": 1.0, "tank_T_low_J": 0.2,
            "intervention": [15.0, 4.0, 6.0], "still_speed_m_s": 0.005, "max_error_m": 0.05, "target_rad": 1.0472}
    return m, plan


def test_door_claims_outcomes_and_invalid_runs():
    from varimp_tools.door_experiment import door_claims
    m, plan = door_metrics(U_constrained_end_N=30.0)
    got = [c["verdict"] for c in door_claims(m, plan)]
    assert got == [claims.HOLDS, claims.NO_DIFF, claims.HOLDS, claims.HOLDS, claims.HOLDS, claims.HOLDS, claims.HOLDS, claims.HOLDS]
    m, plan = door_metrics(U_constrained_end_N=20.0, tank_cut_steps=7, e_constrained_first_half_rms_mm=25.0)
    c = door_claims(m, plan)
    assert c[2]["verdict"] == claims.FAILS and "RMS over the first half 20.00 / 15.00 / 25.00 mm" in c[2]["numbers"]
    assert c[4]["verdict"] == claims.FAILS and "890 N/m in Case 1 against 890 N/m in Case 3" in c[4]["why"]
    assert c[5]["verdict"] == claims.FAILS and "steps cut 0 / 0 / 7" in c[5]["numbers"]
    m["intervention"]["K_change_in_window_N_m"] = 12.0
    m["intervention"]["opened_angle_rad"] = 0.8
    c = door_claims(m, plan)
    assert c[6]["verdict"] == claims.FAILS and c[7]["verdict"] == claims.FAILS and "14.2 deg short" in c[7]["why"]
    m["intervention"]["still_in_window_s"] = 0.0
    assert door_claims(m, plan)[6]["verdict"] == claims.NO_DIFF
    m["case2"]["valid"] = False
    c = door_claims(m, plan)
    assert [x["verdict"] for x in c[:6]] == [claims.NOT_MEASURED] * 6 and c[0]["numbers"] == "invalid: case2"


def test_a_level_without_valid_runs_is_not_measured():
    rows = []
    for L in (3, 4, 5):
        rows += rows_of({"off": 0.08, "velocity": 0.1, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.3, "adaptive": 0.1}, level=L)
    for r in rows:
        if r["level"] == 5 and r["law"] == "off":
            r["valid"] = False   # e.g. the human's wrench refused above the bound
    c = paper2_claims(rows, LAWS, [3, 4, 5], False)
    assert c[0]["verdict"] == claims.HOLDS and c[0]["claim"].endswith("(of the levels measured)")
    assert "L5 not measured" in c[0]["numbers"] and "not measured at L5 (valid runs: control off 0, velocity-based 3" in c[0]["numbers"]
    # P_F at L5 has no control-off mean to compare with: the text says "-", never "nan"
    assert "P_F learning L3 50, L4 50, L5 - % vs velocity-based -50, -50, - %" in c[0]["numbers"]
    table = "\n".join(work_table(rows, LAWS, [3, 4, 5]))
    assert "| 5 | control off | - | - | - | - | - | - |" in table and "nan" not in table.lower()
    assert "| 5 | velocity-based | +0.300 |" in table
    assert claims.num(float("nan")) == "-" and claims.num(float("inf"), ".1f") == "-" and claims.num(-1.25, "+.1f") == "-1.2"
    assert claims.compare([], [1.0]) == claims.NOT_MEASURED and claims.all_of([claims.HOLDS, claims.NOT_MEASURED]) == claims.NOT_MEASURED
    for r in rows:
        if r["law"] == "off":
            r["valid"] = False
    assert paper2_claims(rows, LAWS, [3, 4, 5], False)[0]["verdict"] == claims.NOT_MEASURED


def test_the_disturbance_claim_compares_and_prints_the_subjects_means():
    # 2 subjects; subject 2 with one trial: the per-run mean (58.33 %) differs from the subjects' mean (58.5 %)
    base = rows_of({"off": 0.08, "velocity": 0.1, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.3, "adaptive": 0.1})
    first = {(1, 0): 0.58, (1, 1): 0.58, (1, 2): 0.58, (2, 0): 0.59}
    rows = [r for r in base if r["law"] != "adaptive"]
    for (s, t), f in first.items():
        rows.append({**row("adaptive", 0.03, 0.1, t), "subject": s, "d_hat_rel_err_first": f, "d_hat_rel_err": f - 0.02,
                     "d_fit_rel_err": 0.5})
    (c,) = [c for c in paper2_claims(rows, LAWS, [], False) if c["claim"].startswith("the learned disturbance")]
    assert c["verdict"] == claims.HOLDS  # 56.5 % vs 58.5 %: 2 points, above 2 % of 58.5 % (1.17) and 2 s.e. (1.41)
    assert c["numbers"] == "|d^ - d| / |d| 58.5 % in the first half of the task window, 56.5 % in the second"


def test_the_claims_print_the_means_they_compare():
    # subject 1: three trials of E 0.02, subject 2: one of 0.05: the verdict's mean is 0.035, the runs' 0.0275
    rows = [r for r in rows_of({"off": 0.08, "velocity": 0.1, "adaptive": 0.03}, {"off": 0.2, "velocity": 0.3, "adaptive": 0.1})
            if r["law"] != "adaptive"]
    rows += [row("adaptive", 0.02, 0.1, t) for t in range(3)] + [{**row("adaptive", 0.05, 0.1, 0), "subject": 2}]
    rows += [{**r, "subject": 2} for r in rows if r["law"] != "adaptive" and r["trial"] == 0]
    c = paper2_claims(rows, LAWS, [], False)[0]
    assert c["numbers"] == "control off 0.0800, velocity-based 0.1000, impedance learning (adaptive) 0.0350 m s"
    # and a reason's numbers are the compared ones too: learning's E 0.10 (3 trials) and 0.16 (1 trial): 0.13, not 0.115
    rows = [r for r in rows if r["law"] != "adaptive"]
    rows += [row("adaptive", 0.10, 0.1, t) for t in range(3)] + [{**row("adaptive", 0.16, 0.1, 0), "subject": 2}]
    c = paper2_claims(rows, LAWS, [], False)[0]
    assert c["verdict"] == claims.NO_DIFF  # 0.05 above, inside twice the standard error (0.06)
    assert "control off: E 0.0800 vs learning 0.1300 m s (learning 0.05 m s above" in c["why"]


def test_the_iteration_claim_prints_each_iteration_as_the_verdict_weighs_it():
    # subject 1: three trials with E per pass 0.012, 0.010; subject 2: one trial with 0.016, 0.012. The subjects'
    # means: 0.014, 0.011 (the runs' means would be 0.013, 0.0105)
    rows = [r for r in rows_of({"off": 0.08, "velocity": 0.1, "ilc": 0.03}, {"off": 0.2, "velocity": 0.3, "ilc": 0.1})
            if r["law"] != "ilc"]
    def ilc(subject, trial, passes):
        return {**row("ilc", 0.03, 0.1, trial), "subject": subject, "E_pass": passes, "E_first": passes[0],
                "E_last": passes[-1], "still_run_s": [1.0], "iteration_still_s": 0.5, "iterations_counted": 2}
    rows += [ilc(1, t, [0.012, 0.010]) for t in range(3)] + [ilc(2, 0, [0.016, 0.012])]
    (c,) = [c for c in paper2_claims(rows, ["off", "velocity", "ilc"], [], True) if c["claim"].startswith("with impedance")]
    assert c["numbers"] == "E per iteration 0.0140, 0.0110 m s; iterations counted 2.0 of 2"
    assert "learning's last-iteration E 0.0110 m s vs first 0.0140 m s" in c["why"]
