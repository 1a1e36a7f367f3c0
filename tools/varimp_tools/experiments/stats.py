"""The comparisons behind every verdict: one object holds the samples it compared, the estimate, the effect size
and the interval, and gives the verdict, so that a report prints the numbers it judged and no others.

Kinds of comparison (a claim that a lies below, or above, b; or that y rises, or falls, with x):
- paired: the samples are matched (the same subjects, or a single subject's trials with the same seeds, under
  two conditions; the first and last iteration of the same runs). The estimate is the mean of the differences
  a_i - b_i, its 95 % interval mean +- t(0.975, n - 1) s / sqrt(n) (scipy.stats.t).
- independent: unmatched samples, Welch's interval with the Welch-Satterthwaite degrees of freedom.
- single: one deterministic lock-step run each (paper 1's cases): no spread to estimate, so the interval is the
  estimate +- the reader's floor below.
- trend: y over x (a metric over the disturbance level, one point per trial: 5 levels x 5 trials), the slope of
  a least-squares line with its 95 % interval over n - 2 degrees of freedom. Chosen over Spearman's rho on the
  five level means because five points give Spearman a smallest two-sided p of 1/60 and no interval, while the
  slope uses every trial, has an interval and an effect size (the change over the levels' range).

A difference is measurable when its interval excludes zero and it exceeds FLOOR (2 %) of the larger mean: a
lock-step run repeats to the last bit, and 2 % is about what a reader of the papers' bar plots can tell apart.
The effect size is the estimate relative to the reference b's mean (trend: the change over the range of x
relative to y's mean; for values in percent, such as P_E and P_F, the change itself in points).

Outcomes: HOLDS (measurable, in the claimed direction, and at least the effect the paper's words imply),
FAILS (measurable the other way, or the right way but smaller than the words imply), NO_DIFF (not measurable),
NOT_MEASURED (a sample missing or not finite)."""

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats as sps

HOLDS, FAILS, NO_DIFF, NOT_MEASURED = "holds", "does NOT hold", "no measurable difference", "not measured"
FLOOR = 0.02
LEVEL = 0.95


def num(v, spec=".4f"):
    """A number for a report's text, "-" where there is none, never "nan"."""
    return format(v, spec) if isinstance(v, (int, float, np.floating)) and math.isfinite(v) else "-"


def num4(v):
    return num(v, ".4g")


@dataclass(frozen=True)
class Comparison:
    """a against b (or, kind "trend", y over x in a and b). All numbers in the unit of the metric."""

    kind: str
    a_name: str
    b_name: str
    a: tuple
    b: tuple
    unit: str = ""
    percent: bool = False  # the values are percentages: the effect is in points, not relative
    estimate: float = float("nan")  # mean(a - b), mean(a) - mean(b), or the slope
    low: float = float("nan")
    high: float = float("nan")
    effect: float = float("nan")  # relative (a fraction) or, with percent, in points
    dof: float = float("nan")
    floor: float = float("nan")  # the smallest measurable |estimate|

    @property
    def n(self):
        return len(self.a)

    @property
    def measured(self):
        return (
            self.n > 0
            and len(self.b) > 0
            and all(math.isfinite(v) for v in (*self.a, *self.b))
            and math.isfinite(self.estimate)
        )

    def direction(self):
        """+1 measurably above, -1 measurably below, 0 not measurable."""
        if not self.measured:
            return 0
        if self.low > 0 and self.estimate > self.floor:
            return 1
        if self.high < 0 and self.estimate < -self.floor:
            return -1
        return 0

    def outcome(self, sign, min_effect=0.0):
        """The verdict on "a lies below b" (sign -1), "above" (+1), or "y falls / rises with x", needing an effect of
        at least min_effect (a fraction; points with percent values)."""
        if not self.measured:
            return NOT_MEASURED
        d = self.direction()
        if d == 0:
            return NO_DIFF
        if d != sign:
            return FAILS
        return HOLDS if min_effect <= 0 or abs(self.effect) >= min_effect else FAILS

    def outcome_within(self, max_effect):
        """The verdict on "no obvious difference": holds unless the difference is measurable and at least max_effect."""
        if not self.measured:
            return NOT_MEASURED
        return FAILS if self.direction() != 0 and abs(self.effect) >= max_effect else HOLDS

    def effect_text(self):
        if not math.isfinite(self.effect):
            return "relative effect -"
        if self.percent:
            return f"{self.effect:+.1f} points"
        return f"{100 * self.effect:+.1f} %"

    def text(self):
        """The compared numbers, as the verdict read them."""
        u = f" {self.unit}" if self.unit else ""
        if not self.measured:
            return f"{self.a_name} vs {self.b_name}: not measured ({self.n} and {len(self.b)} samples)"
        if self.kind == "trend":
            return (
                f"{self.a_name}: slope {num4(self.estimate)}{u} per {self.b_name}, 95 % CI [{num4(self.low)}, "
                f"{num4(self.high)}] over {self.n} points, change over the range {self.effect_text()}"
            )
        how = {
            "paired": f"paired over {self.n}",
            "independent": f"Welch over {self.n} and {len(self.b)}",
            "single": "single runs, the interval is the 2 % floor",
        }[self.kind]
        return (
            f"{self.a_name} {num4(float(np.mean(self.a)))} vs {self.b_name} {num4(float(np.mean(self.b)))}{u}: "
            f"difference "
            f"{num4(self.estimate)}{u} ({self.effect_text()}), 95 % CI [{num4(self.low)}, {num4(self.high)}] ({how})"
        )

    def record(self):
        """The comparison for claims.json."""
        return {
            "kind": self.kind,
            "a": self.a_name,
            "b": self.b_name,
            "a_samples": list(self.a),
            "b_samples": list(self.b),
            "unit": self.unit,
            "estimate": self.estimate,
            "interval": [self.low, self.high],
            "effect": self.effect,
            "effect_unit": "points" if self.percent else "fraction",
            "dof": self.dof,
            "floor": self.floor,
        }


def _finite(a, b):
    return len(a) > 0 and len(b) > 0 and all(math.isfinite(v) for v in (*a, *b))


def _floor(a, b):
    return FLOOR * max(abs(float(np.mean(a))), abs(float(np.mean(b))))


def _effect(estimate, b, percent):
    if percent:
        return estimate
    ref = abs(float(np.mean(b)))
    return estimate / ref if ref > 0 else float("nan")


def paired(a, b, a_name, b_name, unit="", percent=False):
    """a_i against b_i, matched pairs (equal lengths, same order)."""
    a, b = tuple(map(float, a)), tuple(map(float, b))
    if len(a) != len(b):
        raise ValueError(f"paired samples of different lengths: {len(a)} and {len(b)}")
    c = Comparison("paired", a_name, b_name, a, b, unit, percent)
    if not _finite(a, b):
        return c
    d = np.subtract(a, b)
    est = float(np.mean(d))
    if len(d) > 1:
        half = float(sps.t.ppf(0.5 + LEVEL / 2, len(d) - 1) * np.std(d, ddof=1) / math.sqrt(len(d)))
    else:
        half = _floor(a, b)  # one pair: no spread to estimate
    return Comparison(
        "paired",
        a_name,
        b_name,
        a,
        b,
        unit,
        percent,
        est,
        est - half,
        est + half,
        _effect(est, b, percent),
        len(d) - 1,
        _floor(a, b),
    )


def independent(a, b, a_name, b_name, unit="", percent=False):
    """Welch's comparison of the means of unmatched samples."""
    a, b = tuple(map(float, a)), tuple(map(float, b))
    c = Comparison("independent", a_name, b_name, a, b, unit, percent)
    if not _finite(a, b):
        return c
    est = float(np.mean(a) - np.mean(b))
    va = np.var(a, ddof=1) / len(a) if len(a) > 1 else 0.0
    vb = np.var(b, ddof=1) / len(b) if len(b) > 1 else 0.0
    se = math.sqrt(va + vb)
    if se > 0:
        dof = (va + vb) ** 2 / (
            (va**2 / (len(a) - 1) if len(a) > 1 else 0) + (vb**2 / (len(b) - 1) if len(b) > 1 else 0)
        )
        half = float(sps.t.ppf(0.5 + LEVEL / 2, dof) * se)
    else:
        dof, half = float("nan"), _floor(a, b)
    return Comparison(
        "independent",
        a_name,
        b_name,
        a,
        b,
        unit,
        percent,
        est,
        est - half,
        est + half,
        _effect(est, b, percent),
        dof,
        _floor(a, b),
    )


def single(a, b, a_name, b_name, unit="", percent=False, scale=0.0):
    """One deterministic run against another: measurable beyond the 2 % floor of the larger value (or of scale, the
    quantity's own size, where both values are small beside it: an error at the start against its RMS)."""
    a, b = (float(a),), (float(b),)
    c = Comparison("single", a_name, b_name, a, b, unit, percent)
    if not _finite(a, b):
        return c
    est, fl = a[0] - b[0], max(_floor(a, b), FLOOR * abs(scale))
    # the interval is the floor itself: "measurable" is then |estimate| > floor (the interval excludes zero)
    return Comparison(
        "single", a_name, b_name, a, b, unit, percent, est, est - fl, est + fl, _effect(est, b, percent), 0, fl
    )


def trend(x, y, y_name, x_name, unit="", percent=False):
    """The least-squares slope of y over x with its interval (n - 2 degrees of freedom)."""
    x, y = tuple(map(float, x)), tuple(map(float, y))
    c = Comparison("trend", y_name, x_name, y, x, unit, percent)
    if not _finite(y, x) or len(set(x)) < 2 or len(y) < 3:
        return c
    fit = sps.linregress(x, y)
    half = float(sps.t.ppf(0.5 + LEVEL / 2, len(y) - 2) * fit.stderr)
    span = max(x) - min(x)
    change = fit.slope * span
    mean_y = abs(float(np.mean(y)))
    effect = change if percent else (change / mean_y if mean_y > 0 else float("nan"))
    floor = FLOOR * max(abs(v) for v in y) / span  # a change over the range below 2 % of y is not measurable
    return Comparison(
        "trend",
        y_name,
        x_name,
        y,
        x,
        unit,
        percent,
        float(fit.slope),
        float(fit.slope) - half,
        float(fit.slope) + half,
        effect,
        len(y) - 2,
        floor,
    )


@dataclass
class Matched:
    """Samples of two conditions matched by key (subject, or trial): the keys both have, in order."""

    keys: list = field(default_factory=list)
    a: list = field(default_factory=list)
    b: list = field(default_factory=list)


def match(a_by_key, b_by_key):
    """The pairs of two {key: value} maps over the keys both hold (a subject invalid under one condition drops out)."""
    keys = sorted(set(a_by_key) & set(b_by_key))
    return Matched(keys, [a_by_key[k] for k in keys], [b_by_key[k] for k in keys])


def all_of(outcomes):
    """Several comparisons that must all hold: FAILS if one fails, else NOT_MEASURED if one could not be measured,
    else NO_DIFF if one is not measurable, else HOLDS."""
    outcomes = list(outcomes)
    for o in (FAILS, NOT_MEASURED, NO_DIFF):
        if o in outcomes:
            return o
    return HOLDS if outcomes else NOT_MEASURED
