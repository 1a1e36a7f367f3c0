"""The claims registry's types: a claim as the paper states it, and a verdict made of the comparisons that judged it.

A Claim is data: a stable id (p1.* for Wu et al. 2021, p2.* for Xing et al. 2023), where the paper says it, its
words (quoted from the paper's text), what is tested, and the effect size those words imply with the reason for
it. A Verdict holds the Comparison objects (experiments/stats.py) it was made from: the numbers a report prints
are their text(), so no report can print numbers other than those judged. claims.json holds record() of each."""

from dataclasses import dataclass, field

from varimp_tools.experiments import stats

# The effect sizes the papers' words imply (a fraction of the reference condition's mean; points for P_E, P_F):
ANY = 0.0  # "less", "lower", "reduces", "improves", "outperforms", "slightly": any measurable difference
MUCH = 0.20  # "much larger", "clear decrease", "obvious": a fifth, what a reader of the papers' bar plots calls large
MUCH_POINTS = 20.0  # the same for P_E / P_F, in percentage points
WELL = 0.25  # "well identified": at most a quarter of the disturbance left unexplained


@dataclass(frozen=True)
class Claim:
    id: str
    paper: str  # paper and place: "paper 2, Sec. V-A, Fig. 4"
    words: str  # the paper's own words
    test: str  # what is compared here
    effect: str  # the effect size the words imply, and why


@dataclass
class Verdict:
    claim: Claim
    outcome: str
    comparisons: list = field(default_factory=list)
    why: str = ""  # where it does not hold: a reason from the data (diagnostics beside the compared numbers)
    note: str = ""  # a caveat that holds whatever the outcome (e.g. "a property of the controller")

    def numbers(self):
        return "; ".join(c.text() for c in self.comparisons)

    def record(self):
        return {
            "id": self.claim.id,
            "paper": self.claim.paper,
            "words": self.claim.words,
            "claim": self.claim.test,
            "effect_implied": self.claim.effect,
            "verdict": self.outcome,
            "numbers": self.numbers(),
            "comparisons": [c.record() for c in self.comparisons],
            "why": self.why if self.outcome != stats.HOLDS else "",
            "note": self.note,
        }


def verdict(claim, comparisons, outcome, why="", note=""):
    return Verdict(claim, outcome, list(comparisons), why, note)


def render(rec):
    """A claims.json record as a report line."""
    line = (
        f'- **{rec["verdict"]}** `{rec["id"]}` ({rec["paper"]}): {rec["claim"]}. Paper: "{rec["words"]}" '
        f"(effect implied: {rec['effect_implied']}). {rec['numbers']}"
    )
    if rec.get("note"):
        line += f". Note: {rec['note']}"
    return line + (f". Why: {rec['why']}" if rec.get("why") else "")
