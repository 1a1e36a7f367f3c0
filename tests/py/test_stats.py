"""The comparisons behind every verdict (tools/varimp_tools/experiments/stats.py) on crafted samples: each kind's four
outcomes, paired against independent giving different verdicts on the same numbers, the trend test on crafted level
means, intervals against scipy's own, and a property test: the numbers a comparison prints are the ones it judged."""

import math
import re

import numpy as np
import pytest
from scipy import stats as sps

from varimp_tools.experiments import stats


def test_paired_four_outcomes_and_the_t_interval():
    a, b = [1.0, 1.1, 0.9, 1.05, 0.95], [1.2, 1.32, 1.08, 1.27, 1.13]
    c = stats.paired(a, b, "a", "b", "m s")
    d = np.subtract(a, b)
    half = sps.t.ppf(0.975, 4) * d.std(ddof=1) / math.sqrt(5)  # t(0.975, 4) = 2.776, not 2
    assert c.estimate == pytest.approx(d.mean()) and (c.low, c.high) == pytest.approx(
        (d.mean() - half, d.mean() + half)
    )
    assert c.effect == pytest.approx(d.mean() / np.mean(b)) and c.dof == 4
    assert c.outcome(-1) == stats.HOLDS  # a below b, measurably
    assert c.outcome(+1) == stats.FAILS  # not above
    assert c.outcome(-1, min_effect=0.5) == stats.FAILS  # below, but not by the half "much" would need here
    assert stats.paired(a, [x + 0.001 for x in a], "a", "b").outcome(-1) == stats.NO_DIFF  # inside the 2 % floor
    assert stats.paired(a, [x * (1 + 0.1 * (-1) ** i) for i, x in enumerate(a)], "a", "b").outcome(-1) == stats.NO_DIFF
    assert stats.paired([], [], "a", "b").outcome(-1) == stats.NOT_MEASURED
    assert stats.paired([1.0, float("nan")], [2.0, 3.0], "a", "b").outcome(-1) == stats.NOT_MEASURED
    with pytest.raises(ValueError):
        stats.paired([1.0], [1.0, 2.0], "a", "b")


def test_paired_and_independent_differ_on_the_same_numbers():
    """Subjects differ much among themselves, each one a little between conditions: paired, the difference stands out
    of the subjects' spread; as independent samples it is lost in it."""
    subjects = np.array([0.5, 1.0, 1.5, 2.0, 2.5, 3.0])
    a, b = subjects * 0.95, subjects
    p, i = stats.paired(a, b, "a", "b"), stats.independent(a, b, "a", "b")
    assert p.outcome(-1) == stats.HOLDS and i.outcome(-1) == stats.NO_DIFF
    ref = sps.ttest_ind(a, b, equal_var=False)  # Welch: the same interval as scipy's
    se = abs(i.estimate / ref.statistic)
    assert i.high - i.estimate == pytest.approx(sps.t.ppf(0.975, ref.df) * se, rel=1e-9)


def test_independent_and_single_outcomes():
    assert stats.independent([1.0, 1.1, 0.9], [2.0, 2.1, 1.9], "a", "b").outcome(-1) == stats.HOLDS
    assert stats.independent([2.0, 2.1, 1.9], [1.0, 1.1, 0.9], "a", "b").outcome(-1) == stats.FAILS
    assert stats.independent([1.0, 2.0, 0.5], [1.1, 1.6, 0.9], "a", "b").outcome(-1) == stats.NO_DIFF
    assert stats.independent([], [1.0], "a", "b").outcome(-1) == stats.NOT_MEASURED
    assert stats.single(1.0, 2.0, "a", "b").outcome(-1) == stats.HOLDS
    assert stats.single(2.0, 1.0, "a", "b").outcome(-1) == stats.FAILS
    assert stats.single(1.0, 1.01, "a", "b").outcome(-1) == stats.NO_DIFF  # within 2 %
    assert stats.single(1e-6, 2e-6, "a", "b", scale=1.0).outcome(-1) == stats.NO_DIFF  # tiny beside the quantity's size
    assert stats.single(float("nan"), 1.0, "a", "b").outcome(-1) == stats.NOT_MEASURED
    assert stats.single(1.0, 0.0, "a", "b").outcome(+1) == stats.HOLDS  # no relative effect, still measurable


def test_no_obvious_difference():
    big = stats.paired([50.0, 52.0, 51.0], [10.0, 11.0, 10.5], "a", "b", "%", percent=True)
    small = stats.paired([12.0, 13.0, 12.5], [10.0, 11.0, 10.5], "a", "b", "%", percent=True)
    assert big.outcome_within(20.0) == stats.FAILS and small.outcome_within(20.0) == stats.HOLDS
    assert big.effect_text() == "+40.5 points"


def test_trend_on_crafted_level_means():
    """Five levels, five trials each: rising means are a measurable positive slope whose interval matches
    scipy.stats.linregress's; flat means are not measurable; falling ones fail a claimed rise."""
    rng = np.random.default_rng(4)
    levels = np.repeat([1, 2, 3, 4, 5], 5)
    rise = 10.0 * levels + rng.normal(0, 1.0, len(levels))
    c = stats.trend(levels, rise, "P", "level", "%", percent=True)
    fit = sps.linregress(levels, rise)
    assert c.estimate == pytest.approx(fit.slope) and c.high - c.estimate == pytest.approx(
        sps.t.ppf(0.975, 23) * fit.stderr
    )
    assert c.outcome(+1) == stats.HOLDS and c.effect == pytest.approx(
        4 * fit.slope
    )  # the change over L1..L5, in points
    flat = stats.trend(levels, 50 + rng.normal(0, 3.0, len(levels)), "P", "level", "%", percent=True)
    assert flat.outcome(+1) == stats.NO_DIFF
    assert stats.trend(levels, -rise, "P", "level", "%", percent=True).outcome(+1) == stats.FAILS
    assert stats.trend([1, 1, 1], [1.0, 2.0, 3.0], "P", "level").outcome(+1) == stats.NOT_MEASURED


def test_all_of():
    assert stats.all_of([stats.HOLDS, stats.NO_DIFF]) == stats.NO_DIFF
    assert stats.all_of([stats.NO_DIFF, stats.FAILS, stats.NOT_MEASURED]) == stats.FAILS
    assert stats.all_of([stats.HOLDS, stats.NOT_MEASURED]) == stats.NOT_MEASURED
    assert stats.all_of([stats.HOLDS, stats.HOLDS]) == stats.HOLDS and stats.all_of([]) == stats.NOT_MEASURED


def test_the_printed_numbers_are_the_compared_ones():
    """Property over random samples of every kind: the means, the difference and the interval in a comparison's text
    are its samples' and its estimate's, to the printed precision; its record carries the same samples."""
    rng = np.random.default_rng(17)
    for _ in range(200):
        n = int(rng.integers(2, 9))
        a, b = rng.lognormal(0, 1, n), rng.lognormal(0, 1, n)
        for c in (
            stats.paired(a, b, "a", "b", "J"),
            stats.independent(a, b, "a", "b", "J"),
            stats.single(a[0], b[0], "a", "b", "J"),
        ):
            number = r"([-+]?\d*\.?\d+(?:e[-+]?\d+)?)"
            m = re.match(
                rf"a {number} vs b {number} J: difference {number} J \(.*\), 95 % CI \[{number}, {number}\]", c.text()
            )
            got = [float(x) for x in m.groups()]
            assert got[0] == pytest.approx(np.mean(c.a), rel=1e-3) and got[1] == pytest.approx(np.mean(c.b), rel=1e-3)
            assert got[2] == pytest.approx(c.estimate, rel=1e-3, abs=1e-12)
            assert got[3:] == pytest.approx([c.low, c.high], rel=1e-3, abs=1e-12)
            r = c.record()
            assert r["a_samples"] == list(c.a) and r["b_samples"] == list(c.b) and r["interval"] == [c.low, c.high]
            if c.kind != "single":
                assert list(c.a) == pytest.approx(list(a)) and list(c.b) == pytest.approx(list(b))
