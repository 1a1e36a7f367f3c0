"""Report files are strict JSON: non-finite numbers are null, numpy values plain, text escaped, and the
readers of our own reports (door_claims on a metrics.json read back) work on what was written."""

import json
import math

import numpy as np
import pytest
from test_claims import door_metrics

from varimp_tools import strict_json
from varimp_tools.experiments import stats
from varimp_tools.experiments.door_report import door_claims


def strict_loads(text):
    def refuse(name):
        raise ValueError(f"{name} is not JSON")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_are_null_and_numpy_values_plain():
    doc = {
        "a": float("nan"),
        "b": [1.0, float("inf"), -float("inf")],
        "c": np.float64("nan"),
        "d": np.array([0.5, np.nan]),
        "e": np.int64(3),
        "f": np.bool_(True),
        "g": (np.float32(0.25),),
        "h": 'say "hi"\n\\',
        "i": None,
    }
    got = strict_loads(strict_json.dumps(doc))
    assert got == {
        "a": None,
        "b": [1.0, None, None],
        "c": None,
        "d": [0.5, None],
        "e": 3,
        "f": True,
        "g": [0.25],
        "h": 'say "hi"\n\\',
        "i": None,
    }
    assert type(got["e"]) is int and type(got["f"]) is bool


def test_a_value_json_cannot_hold_is_an_error_not_output():
    with pytest.raises(TypeError):
        strict_json.dumps({"x": object()})


def test_write_is_atomic_and_indented(tmp_path):
    p = tmp_path / "metrics.json"
    strict_json.write(p, {"x": math.nan})
    assert p.read_text() == '{\n  "x": null\n}\n'
    with pytest.raises(TypeError):
        strict_json.write(p, {"x": object()})
    assert p.read_text() == '{\n  "x": null\n}\n' and [f.name for f in tmp_path.iterdir()] == ["metrics.json"]


def test_door_claims_read_back_from_a_written_metrics_file(tmp_path):
    m, plan = door_metrics(U_constrained_end_N=30.0)
    m["intervention"]["still_in_window_s"] = 0.0
    m["intervention"]["K_change_in_window_N_m"] = float("nan")  # no still window: no value, written as null
    strict_json.write(tmp_path / "metrics.json", m)
    back = strict_loads((tmp_path / "metrics.json").read_text())
    assert back["intervention"]["K_change_in_window_N_m"] is None
    assert [c["verdict"] for c in door_claims(back, plan)] == [c["verdict"] for c in door_claims(m, plan)]
    held = {c["id"]: c for c in door_claims(back, plan)}["p1.fig5c.gmr_stops_while_held"]
    assert held["verdict"] == stats.NOT_MEASURED  # the hand never stood still: nothing to measure
    strict_loads(strict_json.dumps(door_claims(back, plan)))  # the claims' records are strict JSON too


def test_check_names_every_file_that_is_not_strict(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "ok.json").write_text('{"x": null}')
    (tmp_path / "a" / "inf.json").write_text('{"x": Infinity}')
    (tmp_path / "nan.json").write_text("[NaN]")
    bad = sorted(p.name for p, _ in strict_json.problems([tmp_path]))
    assert bad == ["inf.json", "nan.json"]
    assert strict_json.main(["check", str(tmp_path / "a")]) == 1
    (tmp_path / "a" / "inf.json").unlink()
    assert strict_json.main(["check", str(tmp_path / "a")]) == 0
