"""Paper 2's verdicts: each claim of experiments/paper2_claims.py judged on a report's rows. One function per kind
of claim; every number a verdict prints is one of its comparisons' (experiments/stats.py)."""

from dataclasses import dataclass

from varimp_tools.experiments import stats
from varimp_tools.experiments.paper2_claims import BY_EXPERIMENT, CLAIMS, ERROR_KEY
from varimp_tools.experiments.paper2_samples import (
    LAW_NAMES,
    d_hat_why,
    error_why,
    improvement,
    level_points,
    units,
    work_why,
)
from varimp_tools.experiments.registry import ANY, MUCH, MUCH_POINTS, WELL, verdict

UNITS = {"E": "m s", "E_path": "m s", "E_r": "m s", "J": "J"}


@dataclass(frozen=True)
class Context:
    rows: list
    laws: tuple  # (off, velocity, learning)
    error: str  # the E the error claims read
    levels: tuple  # the disturbance levels (level experiments), else ()

    @property
    def learn(self):
        return self.laws[-1]


def lower(ctx, a, b, key, level=None, suffix=""):
    """a's key against b's, paired by subject (or trial)."""
    m = stats.match(units(ctx.rows, a, key + suffix, level), units(ctx.rows, b, key + suffix, level))
    return stats.paired(m.a, m.b, f"{LAW_NAMES[a]} {key}{suffix}", f"{LAW_NAMES[b]} {key}{suffix}", UNITS.get(key, ""))


def below(comps, min_effect=ANY):
    return stats.all_of(c.outcome(-1, min_effect) for c in comps)


EXPLAIN = {"J": "work", "E": "error", "E_path": "error"}


def why(ctx, a, b, key):
    """A reason a's key is not below b's, from the runs' diagnostics."""
    return (work_why if EXPLAIN.get(key) == "work" else error_why)(ctx.rows, a, b)


def why_learning(ctx, comps, explain):
    """Reasons for the comparisons of learning against another law that did not hold."""
    return "; ".join(
        f"against {LAW_NAMES[o]}: {explain(ctx.rows, ctx.learn, o)}" for o, c in comps if c.outcome(-1) != stats.HOLDS
    )


def learning_lowest(ctx, claim, key, explain):
    pairs = [(o, lower(ctx, ctx.learn, o, key)) for o in ctx.laws[:-1]]
    comps = [c for _, c in pairs]
    return verdict(claim, comps, below(comps), why_learning(ctx, pairs, explain))


def law_below(ctx, claim, a, b, keys, min_effect=ANY):
    """a below b in every key (E and J), paired; for each that does not hold, its reason."""
    comps = [lower(ctx, a, b, k) for k in keys]
    reasons = [f"{k}: {why(ctx, a, b, k)}" for k, c in zip(keys, comps) if c.outcome(-1, min_effect) != stats.HOLDS]
    return verdict(claim, comps, below(comps, min_effect), "; ".join(reasons))


def well_identified(ctx, claim):
    err = units(ctx.rows, ctx.learn, "d_hat_rel_err")
    c = stats.paired(list(err.values()), [WELL] * len(err), "learning's |d^ - d| / |d|, second half", "the bound 25 %")
    return verdict(claim, [c], c.outcome(-1), d_hat_why(ctx.rows, ctx.learn))


def d_hat_converges(ctx, claim):
    first, last = (
        units(ctx.rows, ctx.learn, "d_hat_rel_err_pass[0]"),
        units(ctx.rows, ctx.learn, "d_hat_rel_err_pass[-1]"),
    )
    m = stats.match(last, first)
    c = stats.paired(m.a, m.b, "learning's |d^ - d| / |d|, last iteration", "first iteration")
    return verdict(claim, [c], c.outcome(-1), d_hat_why(ctx.rows, ctx.learn))


def points_at(ctx, law, key, level, of):
    p, q = improvement(ctx.rows, law, key, level), improvement(ctx.rows, of, key, level)
    m = stats.match(p, q)
    return stats.paired(
        m.a,
        m.b,
        f"{LAW_NAMES[law]} P_{'E' if key != 'J' else 'F'} at L{level}",
        f"{LAW_NAMES[of]}'s",
        "%",
        percent=True,
    )


def no_obvious_advantage(ctx, claim):
    c = points_at(ctx, ctx.learn, ctx.error, ctx.levels[0], ctx.laws[1])
    return verdict(claim, [c], c.outcome_within(MUCH_POINTS))


def rising(ctx, law, key, levels, of=None, name=""):
    x, y = level_points(ctx.rows, law, key, levels, of)
    return stats.trend(x, y, name or f"{LAW_NAMES[law]} P_{'F' if key == 'J' else 'E'}", "level", "%", percent=True)


def benefit_grows(ctx, claim):
    c = rising(ctx, ctx.learn, ctx.error, ctx.levels)
    return verdict(claim, [c], c.outcome(+1))


def no_gain_above_L3(ctx, claim):
    c = rising(ctx, ctx.learn, ctx.error, [L for L in ctx.levels if L >= 3])
    return verdict(
        claim, [c], stats.FAILS if c.direction() == 1 else (stats.HOLDS if c.measured else stats.NOT_MEASURED)
    )


def effort_reduction_grows(ctx, claim):
    comps = [rising(ctx, law, "J", ctx.levels) for law in ctx.laws[1:]]
    return verdict(claim, comps, stats.all_of(c.outcome(+1) for c in comps))


def learning_benefit_larger(ctx, claim):
    a, b = [], []
    for L in ctx.levels:  # every (level, trial) pair
        p, q = improvement(ctx.rows, ctx.learn, "J", L), improvement(ctx.rows, ctx.laws[1], "J", L)
        m = stats.match(p, q)
        a, b = a + m.a, b + m.b
    c = stats.paired(a, b, f"{LAW_NAMES[ctx.learn]} P_F", f"{LAW_NAMES[ctx.laws[1]]}'s", "%", percent=True)
    return verdict(claim, [c], c.outcome(+1))


def advantage_grows(ctx, claim):
    comps = [
        rising(ctx, ctx.learn, k, ctx.levels, of=ctx.laws[1], name=f"learning's P_{n} minus velocity-based's")
        for k, n in ((ctx.error, "E"), ("J", "F"))
    ]
    return verdict(claim, comps, stats.all_of(c.outcome(+1) for c in comps))


def no_gain_over_iterations(ctx, claim, law):
    m = stats.match(units(ctx.rows, law, f"{ctx.error}_pass[-1]"), units(ctx.rows, law, f"{ctx.error}_pass[0]"))
    c = stats.paired(m.a, m.b, f"{LAW_NAMES[law]} {ctx.error}, last iteration", "first iteration", UNITS[ctx.error])
    return verdict(
        claim, [c], stats.FAILS if c.direction() == -1 else (stats.HOLDS if c.measured else stats.NOT_MEASURED)
    )


def first_iteration_similar(ctx, claim):
    m = stats.match(units(ctx.rows, ctx.learn, f"{ctx.error}_pass[0]"), units(ctx.rows, "off", f"{ctx.error}_pass[0]"))
    c = stats.paired(
        m.a, m.b, f"{LAW_NAMES[ctx.learn]} {ctx.error}, first iteration", "control off's", UNITS[ctx.error]
    )
    return verdict(claim, [c], c.outcome_within(MUCH))


def approaches_each_iteration(ctx, claim):
    x, y = [], []
    for r in (r for r in ctx.rows if r["valid"] and r["law"] == ctx.learn and not r.get("unpractised")):
        for k, e in enumerate(r.get(f"{ctx.error}_pass", [])):
            x.append(k + 1)
            y.append(e)
    slope = stats.trend(x, y, f"{LAW_NAMES[ctx.learn]} {ctx.error} per iteration", "iteration", UNITS[ctx.error])
    m = stats.match(
        units(ctx.rows, ctx.learn, f"{ctx.error}_pass[-1]"), units(ctx.rows, ctx.learn, f"{ctx.error}_pass[0]")
    )
    last = stats.paired(
        m.a, m.b, f"{LAW_NAMES[ctx.learn]} {ctx.error}, last iteration", "first iteration", UNITS[ctx.error]
    )
    return verdict(claim, [slope, last], stats.all_of([slope.outcome(-1), last.outcome(-1)]))


def clear_decrease(ctx, claim):
    comps = [lower(ctx, ctx.learn, o, k) for o in ctx.laws[:-1] for k in (ctx.error, "J")]
    return verdict(claim, comps, below(comps, MUCH))


def judges(ctx):
    """The judge of each claim id."""
    off, vel, learn, e = ctx.laws[0], ctx.laws[1], ctx.learn, ctx.error
    lowest_E = lambda c: learning_lowest(ctx, c, e, error_why)
    lowest_J = lambda c: learning_lowest(ctx, c, "J", work_why)
    return {
        "p2.VA.E_learning_lowest": lowest_E,
        "p2.VA.J_learning_lowest": lowest_J,
        "p2.VB.E_learning_lowest": lowest_E,
        "p2.VB.J_learning_lowest": lowest_J,
        "p2.VA.E_velocity_improves": lambda c: law_below(ctx, c, vel, off, [e]),
        "p2.VB.E_velocity_partly": lambda c: law_below(ctx, c, vel, off, [e]),
        "p2.VA.d_hat_well_identified": lambda c: well_identified(ctx, c),
        "p2.VB.d_hat_converges": lambda c: d_hat_converges(ctx, c),
        "p2.VD.learning_outperforms_velocity": lambda c: law_below(ctx, c, learn, vel, [e, "J"]),
        "p2.VC.no_obvious_E_advantage_at_small": lambda c: no_obvious_advantage(ctx, c),
        "p2.VC.E_benefit_grows": lambda c: benefit_grows(ctx, c),
        "p2.VC.no_gain_above_L3": lambda c: no_gain_above_L3(ctx, c),
        "p2.VC.effort_reduction_grows": lambda c: effort_reduction_grows(ctx, c),
        "p2.VC.learning_benefit_larger": lambda c: learning_benefit_larger(ctx, c),
        "p2.VII.advantage_grows": lambda c: advantage_grows(ctx, c),
        "p2.VIA.velocity_lowers_slightly": lambda c: law_below(ctx, c, vel, off, [e, "J"]),
        "p2.VIA.learning_reduces_more": lambda c: law_below(ctx, c, learn, vel, [e, "J"]),
        "p2.VIC.velocity_reduces": lambda c: law_below(ctx, c, vel, off, [e, "J"]),
        "p2.VIC.learning_reduces_more": lambda c: law_below(ctx, c, learn, vel, [e, "J"]),
        "p2.VIB.velocity_slight_improvement": lambda c: law_below(ctx, c, vel, off, [e]),
        "p2.VIB.velocity_no_gain_over_iterations": lambda c: no_gain_over_iterations(ctx, c, vel),
        "p2.VIB.learning_first_iteration_similar": lambda c: first_iteration_similar(ctx, c),
        "p2.VIB.learning_approaches_each_iteration": lambda c: approaches_each_iteration(ctx, c),
        "p2.VIB.learning_clear_decrease": lambda c: clear_decrease(ctx, c),
    }


def judge(experiment, rows, laws, levels=()):
    """The verdicts of an experiment's claims (BY_EXPERIMENT), in the registry's order."""
    ctx = Context(rows, tuple(laws), ERROR_KEY.get(experiment, "E"), tuple(levels or ()))
    j = judges(ctx)
    return [j[cid](CLAIMS[cid]) for cid in BY_EXPERIMENT[experiment]]
