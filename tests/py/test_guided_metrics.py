"""Paper 2's metrics (tools/varimp_tools/guided_metrics.py) against hand-computed logs: the task window, E
(eq. 29), J (eqs. 25, 27) in the task plane, P_E / P_F (eqs. 30-31)."""
import numpy as np
import pytest

from varimp_tools import guided_metrics as gm

DT = 1e-3


def log_of(passes, moving, x, x_h, f_h, v):
    return {"passes": np.array(passes), "moving": np.array(moving, bool), "x": np.array(x, float),
            "x_h": np.array(x_h, float), "f_h": np.array(f_h, float), "v": np.array(v, float)}


def test_window_is_the_pass_movement_not_the_pause():
    #          before   pass 0 moving      pause (pass 0)   after the last
    passes = [-1, -1, 0, 0, 0, 0, 0, 0, 0, 1, 1]
    moving = [0, 0, 1, 0, 1, 1, 0, 0, 0, 0, 0]   # a standing step inside the movement stays in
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
    assert m["E"] == pytest.approx(0.003 * DT) and m["J"] == pytest.approx(1.5 * DT) and m["window_s"] == pytest.approx(3 * DT)
    # repetitive: E of every iteration, J of the last one only (eq. 27)
    passes = [0, 0, 0, 1, 1, 1, 2]
    moving = [1, 1, 0, 1, 1, 0, 0]
    x = [[0.002, 0, 0]] * 3 + [[0.001, 0, 0]] * 3 + [[0.05, 0, 0]]
    f_h = [[1.0, 0, 0]] * 3 + [[2.0, 0, 0]] * 4
    m, w = gm.run_metrics(log_of(passes, moving, x, [[0.0, 0, 0]] * 7, f_h, [[1.0, 0, 0]] * 7), repetitive=True, dt_s=DT)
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
