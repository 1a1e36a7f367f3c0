"""Paper 2's metrics (tools/varimp_tools/guided_metrics.py) against hand-computed logs: the task window, E
(eq. 29), J (eqs. 25, 27) in the task plane, P_E / P_F (eqs. 30-31)."""

import numpy as np
import pytest

from varimp_tools import guided_metrics as gm

DT = 1e-3


def log_of(passes, moving, x, x_h, f_h, v):
    return {
        "passes": np.array(passes),
        "moving": np.array(moving, bool),
        "x": np.array(x, float),
        "x_h": np.array(x_h, float),
        "f_h": np.array(f_h, float),
        "v": np.array(v, float),
    }


def test_window_is_the_pass_movement_not_the_pause():
    #          before   pass 0 moving      pause (pass 0)   after the last
    passes = [-1, -1, 0, 0, 0, 0, 0, 0, 0, 1, 1]
    moving = [0, 0, 1, 0, 1, 1, 0, 0, 0, 0, 0]  # a standing step inside the movement stays in
    w = gm.task_window(np.array(passes), np.array(moving, bool), repetitive=False)
    assert np.flatnonzero(w).tolist() == [2, 3, 4, 5]


def test_repetitive_window_is_the_last_iteration():
    passes = np.array([0, 0, 0, 1, 1, 1, 2, 2, 2, 3])
    moving = np.array([1, 1, 0, 1, 1, 0, 0, 1, 0, 0], bool)
    assert np.flatnonzero(gm.task_window(passes, moving, True)).tolist() == [7]
    assert np.flatnonzero(gm.task_window(passes, moving, False)).tolist() == [0, 1]
    assert not gm.task_window(passes, np.zeros(10, bool), True).any()


def test_E_and_J_by_hand_in_the_plane():
    n = 4
    # planar error (3, 4) mm -> 5 mm; a 2 mm depth below the surface (z) is no path error
    x = [[0.003, 0.004, -0.002]] * n
    x_h = [[0.0, 0.0, 0.0]] * n
    # powers in the plane: 2, -1, 0, 3 W; a z force on a z velocity (pressing) is no planar effort
    f_h = [[2.0, 0, 5], [0, -1.0, 5], [1.0, 0, 5], [0, 3.0, 5]]
    v = [[1.0, 0, 1], [0, 1.0, 1], [0, 1.0, 1], [0, 1.0, 1]]
    w = np.ones(n, bool)
    assert gm.total_error(x, x_h, w, DT) == pytest.approx(n * 0.005 * DT)
    assert gm.effort(f_h, v, w, DT) == pytest.approx((2 + 1 + 0 + 3) * DT)
    assert gm.total_error(x, x_h, w, DT, (0, 1, 2)) == pytest.approx(n * np.sqrt(29e-6) * DT)
    assert gm.effort(f_h, v, w, DT, (0, 1, 2)) == pytest.approx((7 + 4 + 5 + 8) * DT)


def test_run_metrics_leave_out_the_pause_and_the_other_passes():
    # non-repetitive: 3 moving steps with 1 mm error, then a pause holding 10 mm: E = 3 mm x dt
    passes = [-1, 0, 0, 0, 0, 0]
    moving = [0, 1, 1, 1, 0, 0]
    x = [[0.0, 0, 0], [0.001, 0, 0], [0.001, 0, 0], [0.001, 0, 0], [0.01, 0, 0], [0.01, 0, 0]]
    zeros = [[0.0, 0, 0]] * 6
    f_h = [[1.0, 0, 0]] * 6
    v = [[0.5, 0, 0]] * 6
    m, w = gm.run_metrics(log_of(passes, moving, x, zeros, f_h, v), repetitive=False, dt_s=DT)
    assert (
        m["E"] == pytest.approx(0.003 * DT)
        and m["J"] == pytest.approx(1.5 * DT)
        and m["window_s"] == pytest.approx(3 * DT)
    )
    # repetitive: E of every iteration, J of the last one only (eq. 27)
    passes = [0, 0, 0, 1, 1, 1, 2]
    moving = [1, 1, 0, 1, 1, 0, 0]
    x = [[0.002, 0, 0]] * 3 + [[0.001, 0, 0]] * 3 + [[0.05, 0, 0]]
    f_h = [[1.0, 0, 0]] * 3 + [[2.0, 0, 0]] * 4
    m, w = gm.run_metrics(
        log_of(passes, moving, x, [[0.0, 0, 0]] * 7, f_h, [[1.0, 0, 0]] * 7), repetitive=True, dt_s=DT
    )
    assert m["E_pass"] == pytest.approx([0.004 * DT, 0.002 * DT]) and m["E"] == pytest.approx(0.002 * DT)
    assert m["E_first"] == m["E_pass"][0] and m["E_last"] == m["E_pass"][1]
    assert m["J"] == pytest.approx(4 * DT) and m["J_pass"] == pytest.approx([2 * DT, 4 * DT])
    with pytest.raises(ValueError):
        gm.run_metrics(log_of([0] * 3, [0] * 3, zeros[:3], zeros[:3], zeros[:3], zeros[:3]), False)


def test_improvement_is_a_ratio_of_means_with_the_paired_ratios_beside():
    p, paired, spread = gm.improvement_percent([1.0, 3.0], [0.5, 1.5])
    assert (p, paired, spread) == pytest.approx((50.0, 50.0, 0.0))
    # where the two differ: (2 - 1.75) / 2 = 12.5 % against the per-trial 50 % and 0 %
    p, paired, spread = gm.improvement_percent([1.0, 3.0], [0.5, 3.0])
    assert (p, paired, spread) == pytest.approx((12.5, 25.0, 25.0))
    assert gm.improvement_percent([2.0], [3.0])[0] == pytest.approx(-50.0)
    assert np.isnan(gm.improvement_percent([1.0, 2.0], [1.0])[1])


def test_eq13_error_and_the_path_error_on_a_synthetic_run():
    """E_r of eq. 13 integrates ||x - x_r|| over the window; E_path the distance to the nearest point of the shape the
    target traces, here a circle of 0.1 m: a hand 1 cm outside the circle that lags the target by a quarter turn has
    E_path = 0.01 m x T (no path error from the lag) while E against the target is the chord's; by hand."""
    T, R = 2.0, 0.1
    t = np.arange(0, T, DT)
    w = 2 * np.pi / T
    x_h = np.c_[R * np.cos(w * t), R * np.sin(w * t), np.zeros_like(t)]
    lag = w * t - np.pi / 2  # a quarter turn behind, 1 cm outside
    x = np.c_[(R + 0.01) * np.cos(lag), (R + 0.01) * np.sin(lag), np.full_like(t, 0.003)]  # z is no path error
    x_r = x + np.array([0.002, -0.001, 0.05])
    log = {
        **log_of(np.zeros(len(t), int), np.ones(len(t)), x, x_h, np.zeros((len(t), 3)), np.zeros((len(t), 3))),
        "x_r": x_r,
    }
    m, _ = gm.run_metrics(log, repetitive=False)
    assert m["E_path"] == pytest.approx(0.01 * T, rel=2e-3)  # the circle is sampled every 1 ms: 0.3 mm chords
    # a quarter turn between them: |x - x_h| = sqrt(R^2 + (R + 0.01)^2) at every step
    assert m["E"] == pytest.approx(np.sqrt(R**2 + (R + 0.01) ** 2) * T, rel=1e-3)
    assert m["E_r"] == pytest.approx(np.hypot(0.002, 0.001) * T, rel=1e-3)  # in the plane: x_r's z offset left out
    assert (
        "E_r"
        not in gm.run_metrics(
            log_of(np.zeros(len(t), int), np.ones(len(t)), x, x_h, np.zeros((len(t), 3)), np.zeros((len(t), 3))), False
        )[0]
    )


def test_path_error_per_pass_in_a_repetitive_run():
    """Back and forth on a segment: the path error of each pass is its hand's distance off the segment, whatever its
    timing along it; the shape is every pass's target together."""
    n = 1000
    s = np.linspace(0, 1, n)
    passes = np.repeat([0, 1], n)
    target = np.r_[s, s[::-1]]
    x_h = np.c_[target, np.zeros(2 * n), np.zeros(2 * n)]
    off = np.r_[np.full(n, 0.004), np.full(n, 0.001)]
    x = np.c_[np.r_[s**2, s[::-1] ** 0.5], off, np.zeros(2 * n)]  # along the segment at another pace
    m, _ = gm.run_metrics(
        log_of(passes, np.ones(2 * n), x, x_h, np.zeros((2 * n, 3)), np.zeros((2 * n, 3))), repetitive=True
    )
    assert m["E_path_pass"] == pytest.approx([0.004 * n * DT, 0.001 * n * DT], rel=1e-9)
    assert m["E_path_first"] == m["E_path_pass"][0] and m["E_path_last"] == m["E_path_pass"][1] == m["E_path"]
