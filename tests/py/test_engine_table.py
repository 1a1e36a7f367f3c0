"""The README's cross-engine section (tools/varimp_tools/engine_table.py): each claim's verdict on ODE and on MuJoCo
by id from the experiments' own claims.json, a sentence from the numbers for each verdict that differs, spliced
between its markers with the rest of the README byte for byte, the same twice; a missing report is named and
nothing is written."""

import json

from varimp_tools import engine_table as et
from varimp_tools.experiments import registry, stats

AGREE = registry.Claim("p9.a.agrees", "paper 9, Sec. I", "a is above b", "a above b", "any measurable difference")
DIFFER = registry.Claim("p9.b.differs", "paper 9, Sec. II", "c is below d", "c below d", "any measurable difference")


def claims(c_value):
    """Two claims: one that holds whatever c_value, one whose comparison c_value decides."""
    above = stats.single(2.0, 1.0, "a", "b", unit="mm")
    below = stats.single(c_value, 1.0, "c", "d", unit="mm")
    return [
        registry.verdict(AGREE, [above], above.outcome(+1), "").record(),
        registry.verdict(DIFFER, [below], below.outcome(-1), "").record(),
    ]


def make_out(root):
    for engine, c in (("ode", 0.5), ("mujoco", 0.995)):  # MuJoCo's c within the 2 % floor of d
        base = root / et.ENGINES[engine]
        for name in et.EXPERIMENTS:
            d = base / name
            d.mkdir(parents=True, exist_ok=True)
            (d / "claims.json").write_text(json.dumps(claims(c)))
        (base / "field_nonrep" / "plan.json").write_text(
            json.dumps({"wall_s": {"ode": 1000.0, "mujoco": 400.0}[engine]})
        )
    return root


def test_both_engines_verdicts_side_by_side_and_why_they_differ(tmp_path):
    out = make_out(tmp_path / "out")
    readme = tmp_path / "README.md"
    readme.write_text("# varimp\n\n" + et.BEGIN + "\nstale\n" + et.END + "\n\n## Safety\nkept\n")
    assert et.main(["--out", str(out), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert text.startswith("# varimp\n\n" + et.BEGIN) and text.endswith(et.END + "\n\n## Safety\nkept\n")
    assert "stale" not in text
    assert "1000 s on ODE, 400 s on MuJoCo" in text
    assert "| `p9.a.agrees` | holds | holds | 1 mm [0.96, 1.04] | 1 mm [0.96, 1.04] |" in text
    assert "| `p9.b.differs` | holds | no measurable difference |" in text
    # c: -0.5 on ODE against -0.005 on MuJoCo, the ODE interval +-0.02 wide: 24.75 half-widths apart
    assert text.count(
        "1 of 2 verdicts agree; the engines' estimates lie at most 24.75 of the ODE interval's half-width apart "
        "(`p9.b.differs`). Where they differ, from the numbers:"
    ) == len(et.EXPERIMENTS)
    assert (
        "- `p9.b.differs`: holds on ODE, no measurable difference on MuJoCo: c vs d: on ODE -0.5 mm [-0.52, -0.48] "
        "lies below 0 beyond the floor 0.02, effect -50.0 %; on MuJoCo -0.005 mm [-0.025, 0.015] reaches within the "
        "floor 0.02 (or across 0): not measurable."
    ) in text
    again = readme.read_text()
    assert et.main(["--out", str(out), "--readme", str(readme)]) == 0
    assert readme.read_text() == again


def test_a_missing_report_is_named_and_nothing_is_written(tmp_path, capsys):
    out = make_out(tmp_path / "out")
    (out / "mujoco" / "grinding" / "claims.json").unlink()
    readme = tmp_path / "README.md"
    readme.write_text("# varimp\n")
    assert et.main(["--out", str(out), "--readme", str(readme)]) == 1
    assert "mujoco/grinding/claims.json: missing" in capsys.readouterr().err
    assert readme.read_text() == "# varimp\n"


def test_the_stance_study_counted_on_both_engines(tmp_path):
    """With make stance-study on both engines: per claim the stances where it holds on each, and a sentence for each
    stance whose verdict differs, from that stance's claims.json; without it on both, a line says so."""
    out = make_out(tmp_path / "out")
    readme = tmp_path / "README.md"
    readme.write_text("# varimp\n")
    assert et.main(["--out", str(out), "--readme", str(readme)]) == 0
    assert "#### stance (make stance-study): not run on both engines" in readme.read_text()
    stances = [dict(height_m=1.75, front_m=0.3, lateral_m=l, swivel_deg=15.0) for l in (0.0, 0.15)]
    first = next(iter(et.CASE_CLAIMS))
    for engine, c in (("ode", 0.5), ("mujoco", 0.995)):
        base = out / et.ENGINES[engine] / "stance"
        rows = []
        for k, s in enumerate(stances):
            # the second stance's first claim is the one c decides: it differs between the engines
            below = stats.single(c if k else 0.5, 1.0, "c", "d", unit="mm")
            claim = registry.Claim(first, "paper 1", "w", "c below d", "any measurable difference")
            record = registry.verdict(claim, [below], below.outcome(-1), "").record()
            (base / et.stance_name(s)).mkdir(parents=True)
            (base / et.stance_name(s) / "claims.json").write_text(json.dumps([record]))
            rows.append({**s, "ran": True, "verdicts": [record["verdict"]] + ["holds"] * (len(et.CASE_CLAIMS) - 1)})
        rows.append({**stances[0], "lateral_m": 0.3, "ran": False, "reason": "out of reach"})
        (base / "stance.json").write_text(json.dumps(rows))
    assert et.main(["--out", str(out), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "#### stance (out/stance/, out/mujoco/stance/): 2 stances within reach on both engines" in text
    assert f"| `{first}` | 2 of 2 | 1 of 2 | 1 |" in text
    assert (
        f"- `{first}` at H1.75_f0.30_l0.15_s15: holds on ODE, no measurable difference on MuJoCo: c vs d: on ODE "
        "-0.5 mm [-0.52, -0.48] lies below 0"
    ) in text
