"""Verdicts on the papers' claims, as pure functions of the metrics, so a test can hold each to account.

Every comparison has three outcomes: it holds, it does not hold, or the data shows no measurable
difference. A difference is measurable when it exceeds both a relative tolerance of the larger value
(REL_TOL: the run-to-run repeatability of a deterministic lock-step run is far finer; 2 % is what a reader
of the paper's bar plots could tell apart) and, where there are repeated trials, twice the standard error
of the difference of the means (Welch's, independent samples)."""
import math

import numpy as np

HOLDS, FAILS, NO_DIFF = "holds", "does NOT hold", "no measurable difference"
NOT_MEASURED = "not measured"  # the claim's runs are invalid
REL_TOL = 0.02


def num(v, spec=".4f"):
    """A number for a report's text, "-" where there is none (no valid run measured it), never "nan"."""
    return format(v, spec) if math.isfinite(v) else "-"


def _mean_se(v):
    v = np.atleast_1d(np.asarray(v, float))
    se = float(np.std(v, ddof=1) / math.sqrt(len(v))) if len(v) > 1 else 0.0
    return float(np.mean(v)), se


def _bounds(a, b, rel_tol):
    """Means of a and b and the two differences a difference must exceed: rel_tol of the larger mean, and twice
    the standard error of the difference of the means."""
    (ma, sa), (mb, sb) = _mean_se(a), _mean_se(b)
    return ma, mb, rel_tol * max(abs(ma), abs(mb)), 2.0 * math.hypot(sa, sb)


def compare(a, b, rel_tol=REL_TOL):
    """Is a lower than b? a, b: a value or the values over trials. HOLDS (a measurably lower), FAILS
    (measurably higher), NO_DIFF, or NOT_MEASURED when either has no value (its runs were invalid)."""
    if np.size(a) == 0 or np.size(b) == 0:
        return NOT_MEASURED
    ma, mb, rel, se2 = _bounds(a, b, rel_tol)
    if not (math.isfinite(ma) and math.isfinite(mb)):
        return NO_DIFF
    diff = mb - ma
    if abs(diff) <= max(rel, se2):
        return NO_DIFF
    return HOLDS if diff > 0 else FAILS


def margin(a, b, unit="", names=("a", "b"), rel_tol=REL_TOL):
    """How far a lies above or below b, against the smallest difference that is measurable and the two bounds it
    is the larger of, as text."""
    ma, mb, rel, se2 = _bounds(a, b, rel_tol)
    return (f"{names[0]} {abs(ma - mb):.4g}{unit} {'below' if ma < mb else 'above'} {names[1]}, the smallest measurable "
            f"difference {max(rel, se2):.4g}{unit} (the larger of 2 % of the larger mean, {rel:.4g}{unit}, and twice the "
            f"standard error of the difference over {np.size(a)} and {np.size(b)} samples, {se2:.4g}{unit})")


def lowest(a, others, rel_tol=REL_TOL):
    """a lower than each of others: FAILS if any other is measurably lower, else NO_DIFF if any pair cannot
    be told apart, else HOLDS."""
    return all_of([compare(a, o, rel_tol) for o in others])


def highest(a, others, rel_tol=REL_TOL):
    """a higher than each of others (lowest of the negated values)."""
    if np.size(a) == 0 or any(np.size(o) == 0 for o in others):
        return NOT_MEASURED
    return lowest(-np.asarray(a, float), [-np.asarray(o, float) for o in others], rel_tol)


def all_of(outcomes):
    """Combined verdict of several comparisons that must all hold: FAILS if one fails, else NOT_MEASURED if one
    could not be measured, else NO_DIFF if one shows no measurable difference, else HOLDS."""
    outcomes = list(outcomes)
    for o in (FAILS, NOT_MEASURED, NO_DIFF):
        if o in outcomes:
            return o
    return HOLDS


def claim(text, outcome, numbers, why=""):
    """One claim's record: the paper's statement, the verdict, the numbers it rests on and, where it does
    not hold, why (built by the caller from the run's data)."""
    return {"claim": text, "verdict": outcome, "numbers": numbers, "why": why if outcome != HOLDS else ""}


def render(c):
    return f"- {c['verdict']}: {c['claim']} ({c['numbers']})" + (f". Why: {c['why']}" if c["why"] else "")
