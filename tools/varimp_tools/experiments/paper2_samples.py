"""Paper 2's samples for the claims (experiments/paper2_claims.py), from the rows of a report's metrics.json.

The unit of a sample is a subject: the mean of its valid trials (its trials are repeated measures, which differ by
their timing only). With a single subject (the level experiments, as paper 2's Section V-C) the unit is a trial.
Every condition runs the same subjects and the same trial seeds, so two conditions' samples are matched by that key
and compared paired; a subject or trial with no valid run under one of them drops out of that pair."""

import numpy as np

LAW_NAMES = {
    "off": "control off",
    "velocity": "velocity-based",
    "adaptive": "impedance learning (adaptive)",
    "ilc": "impedance learning (iterative)",
}


def recorded(rows):
    """The valid recorded runs (the unpractised operator's companion runs are no sample)."""
    return [r for r in rows if r["valid"] and not r.get("unpractised")]


def value(r, key):
    """A row's key, or an element of a per-pass list: "E_pass[0]", "E_pass[-1]"."""
    if key.endswith("]"):
        name, i = key[:-1].split("[")
        v = r.get(name)
        return float(v[int(i)]) if v else float("nan")
    return float(r.get(key, float("nan")))


def units(rows, law, key, level=None):
    """{unit: value} of key for a law (and level): per subject (its trials' mean) or, with one subject, per trial."""
    rs = [r for r in recorded(rows) if r["law"] == law and r["level"] == level]
    subjects = sorted({r["subject"] for r in rs})
    if len(subjects) > 1:
        return {s: float(np.mean([value(r, key) for r in rs if r["subject"] == s])) for s in subjects}
    return {r["trial"]: value(r, key) for r in rs}


def improvement(rows, law, key, level):
    """{trial: P (eqs. 30-31) of law against control off} [%], each trial paired with control off's same trial."""
    off, other = units(rows, "off", key, level), units(rows, law, key, level)
    return {k: 100.0 * (off[k] - other[k]) / off[k] for k in sorted(set(off) & set(other)) if off[k] != 0}


def level_points(rows, law, key, levels, of=None):
    """(x, y): every (level, trial) point of P (eq. 30-31) of law, or of P_law - P_of (their difference) when of is
    given, for a trend over the levels."""
    x, y = [], []
    for L in levels:
        p = improvement(rows, law, key, L)
        q = improvement(rows, of, key, L) if of else {}
        for k in sorted(p):
            if of and k not in q:
                continue
            x.append(L)
            y.append(p[k] - q[k] if of else p[k])
    return x, y


def mean_of(rows, law, key, level=None):
    v = list(units(rows, law, key, level).values())
    return float(np.mean(v)) if v else float("nan")


def work_why(rows, a, b, level=None):
    """Why a's effort J is not below b's, from the work budget on the motion (the laws' means)."""
    m = {
        law: {
            k: mean_of(rows, law, k, level)
            for k in ("J", "W_h_drive_J", "W_h_brake_J", "W_env_J", "W_law_J", "W_dhat_J")
        }
        for law in (a, b)
    }
    x, y = m[a], m[b]
    return (
        f"work on the motion, {LAW_NAMES[a]} / {LAW_NAMES[b]}: environment {x['W_env_J']:+.3f} / {y['W_env_J']:+.3f} "
        f"J, "
        f"law {x['W_law_J']:+.3f} / {y['W_law_J']:+.3f} J (of it -d^ {x['W_dhat_J']:+.3f} / {y['W_dhat_J']:+.3f} J), "
        f"human "
        f"driving {x['W_h_drive_J']:.3f} / {y['W_h_drive_J']:.3f} J and braking {x['W_h_brake_J']:.3f} / "
        f"{y['W_h_brake_J']:.3f} J; J = |drive| + |brake|, so the {x['J'] - y['J']:+.3f} J are "
        f"{x['W_h_brake_J'] - y['W_h_brake_J']:+.3f} J of braking and {x['W_h_drive_J'] - y['W_h_drive_J']:+.3f} J of "
        f"driving"
    )


def error_why(rows, a, b, level=None):
    """Why a's error is not below b's: the net force of environment and law the human's arm holds against, and the
    deflection it gives the arm."""
    f = {law: mean_of(rows, law, "F_net_mean_N", level) for law in (a, b)}
    K = mean_of(rows, a, "K_h_N_m", level)
    return (
        f"the net force of environment and law on the arm |d + u| averages {f[a]:.2f} N under {LAW_NAMES[a]} and "
        f"{f[b]:.2f} N under {LAW_NAMES[b]} (applied |d| {mean_of(rows, a, 'd_mean_N', level):.2f} N), which a "
        f"{K:.0f} N/m arm yields to by {1e3 * f[a] / K:.1f} / {1e3 * f[b] / K:.1f} mm; RMS error to the target "
        f"{mean_of(rows, a, 'rms_err_mm', level):.1f} / {mean_of(rows, b, 'rms_err_mm', level):.1f} mm"
    )


def d_hat_why(rows, learn):
    fit, lag = mean_of(rows, learn, "d_fit_rel_err"), mean_of(rows, learn, "d_hat_lag_s")
    return (
        f"the best constant eq. 6 model d = K x + K_v x' + k_p fitted to the applied disturbance over the second half "
        f"leaves {100 * fit:.0f} % of it unexplained, and d^ lags d by {lag:.2f} s"
    )
