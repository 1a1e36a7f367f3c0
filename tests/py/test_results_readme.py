"""The README's generated results section (tools/varimp_tools/results_readme.py): made from the reports' own
files, spliced between its markers with the rest of the README byte for byte, the same twice; a missing report
is named and nothing is written."""

import json

import pytest

from varimp_tools import results_readme as rr
from varimp_tools.experiments import registry, stats

CASE = {
    "e_free_rms_mm": 0.85,
    "e_free_peak_mm": 1.5,
    "e_constrained_rms_mm": 17.7,
    "e_constrained_peak_mm": 27.8,
    "e_constrained_first_half_rms_mm": 6.0,
    "F_free_rms_N": 0.17,
    "F_free_peak_N": 0.23,
    "F_constrained_rms_N": 15.9,
    "F_constrained_peak_N": 24.7,
    "U_free_rms_N": 0.18,
    "U_free_peak_N": 0.25,
    "U_constrained_rms_N": 15.8,
    "U_constrained_peak_N": 24.6,
    "k_xy_ratio_mean": 1.3,
    "k_xy_ratio_min": 1.1,
    "k_xy_ratio_max": 1.6,
    "opened_angle_rad": 1.061,
    "valid": True,
    "invalid_reason": None,
}


def make_out(root):
    c = registry.Claim(
        "p9.x.a_claim", "paper 9, Sec. I", "the words of the paper", "a claim", "any measurable difference"
    )
    claim = [registry.verdict(c, [stats.single(1.0, 2.0, "a", "b")], stats.FAILS, "because 3").record()]
    door = root / "door"
    door.mkdir(parents=True)
    (door / "metrics.json").write_text(json.dumps({c: CASE for c in ("case1", "case2", "case3", "intervention")}))
    (door / "plan.json").write_text(
        json.dumps(
            {
                "radius_m": 0.3,
                "hinge_offset_m": [0.02, -0.02],
                "target_rad": 1.0472,
                "cds_xy_ratio_span": [1.26, 1.74],
                "demonstrator": None,
            }
        )
    )
    (door / "claims.json").write_text(json.dumps(claim))
    stance = root / "stance"
    stance.mkdir()
    (stance / "stance.json").write_text(json.dumps([{"ran": True}, {"ran": False}]))
    (stance / "report.md").write_text("# x\n\n- free error C1 lowest: holds in 7 of 9 stances\n")
    for name in rr.PAPER2:
        d = root / name
        d.mkdir()
        laws = ["off", "velocity", "ilc" if "rep" in name and "non" not in name else "adaptive"]
        rows = [
            {"law": l, "valid": True, "E": 0.1 * (i + 1) + 0.01 * t, "J": 0.2, "subject": 1, "trial": t}
            for i, l in enumerate(laws)
            for t in (0, 1)
        ]
        rows.append({"law": "off", "valid": False, "E": 99.0, "J": 99.0})
        (d / "metrics.json").write_text(json.dumps(rows))
        (d / "plan.json").write_text(
            json.dumps(
                {
                    "subjects": [{}],
                    "trials": 2,
                    "levels": [1, 2] if "levels" in name else [],
                    "laws": laws,
                    "repetitive": "rep" in name and "non" not in name,
                }
            )
        )
        (d / "claims.json").write_text(json.dumps(claim))
    for where, names in rr.FIGURES.items():
        for n in names:
            (root / where / n).write_bytes(b"\x89PNG fake")
    return root


def test_section_from_the_reports_spliced_between_the_markers(tmp_path):
    out = make_out(tmp_path / "out")
    readme = tmp_path / "README.md"
    readme.write_text("# varimp\n\nintro\n\n" + rr.BEGIN + "\nstale numbers\n" + rr.END + "\n\n## Safety\nkept\n")
    assert rr.main(["--out", str(out), "--readme", str(readme), "--figures", str(tmp_path / "figs")]) == 0
    text = readme.read_text()
    assert text.startswith("# varimp\n\nintro\n\n" + rr.BEGIN) and text.endswith(rr.END + "\n\n## Safety\nkept\n")
    assert "stale numbers" not in text
    assert "| tracking error, free: RMS / peak [mm] | 0.85 / 1.50 | 0.85 / 1.50 | 0.85 / 1.50 |" in text
    # E of control off over its two valid trials (0.10, 0.11), the invalid 99 left out
    assert "| E [m s] (eq. 29; e = x - x_h, the moving target the subject tracks) | 0.1050 +- 0.0050 |" in text
    assert "2 of 3 runs valid" not in text and "6 of 7 runs valid" in text
    # an experiment's rows without a value read "-", never "nan" (these fake runs have no E_r)
    assert "| E_r [m s] (eq. 13's e = x - x_r) | - +- - |" in text and "nan" not in text
    assert (
        '- **does NOT hold** `p9.x.a_claim` (paper 9, Sec. I): a claim. Paper: "the words of the paper" (effect '
        "implied: "
        "any measurable difference). a 1 vs b 2: difference -1 (-50.0 %)"
    ) in text and text.count(". Why: because 3") == 7
    assert "- free error C1 lowest: holds in 7 of 9 stances" in text and "1 of 2 stances within reach" in text
    assert (tmp_path / "figs" / "door_fig4a_paths_stiffness.png").read_bytes() == b"\x89PNG fake"
    again = readme.read_text()
    assert rr.main(["--out", str(out), "--readme", str(readme), "--figures", str(tmp_path / "figs")]) == 0
    assert readme.read_text() == again


def test_missing_report_is_named_and_nothing_is_written(tmp_path, capsys):
    out = make_out(tmp_path / "out")
    (out / "carving" / "claims.json").unlink()
    readme = tmp_path / "README.md"
    readme.write_text("# varimp\n")
    assert rr.main(["--out", str(out), "--readme", str(readme), "--figures", str(tmp_path / "figs")]) == 1
    assert "carving/claims.json: missing" in capsys.readouterr().err
    assert readme.read_text() == "# varimp\n" and not (tmp_path / "figs").exists()
    with pytest.raises(ValueError):
        rr.splice("a\n" + rr.BEGIN + "\nno end\n", ["x"])
