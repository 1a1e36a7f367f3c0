"""The paper 2 report's own arithmetic (tools/varimp_tools/experiments/guided_analysis.py) on hand-made series: the work
budget (J = driving + braking), the best constant eq. 6 fit, the lag of d^ behind d, the still-spell length."""

import numpy as np
import pytest

from varimp_tools.experiments.guided_analysis import eq6_fit_residual, lag_s, longest_run, work_budget

DT = 1e-3


def test_work_budget_by_hand():
    v = np.array([[1.0, 0, 0], [1.0, 0, 0], [0, 2.0, 0]])
    f_h = np.array([[3.0, 0, 0], [-1.0, 5, 0], [0, -0.5, 7]])  # powers 3, -1, -1
    d = np.array([[0.5, 0, 0], [0.5, 0, 0], [0, 0, 9]])  # 0.5 + 0.5 + 0
    u = np.array([[-2.0, 0, 0], [0, 0, 0], [0, 1.0, 0]])  # -2 + 0 + 2
    d_hat = np.array([[1.0, 0, 0], [0, 0, 0], [0, -1.0, 0]])  # -(1 + 0 - 2)
    w = work_budget(f_h, v, d, u, d_hat, DT)
    assert w["W_h_drive_J"] == pytest.approx(3 * DT) and w["W_h_brake_J"] == pytest.approx(2 * DT)
    assert w["W_env_J"] == pytest.approx(1 * DT) and w["W_law_J"] == pytest.approx(0.0)
    assert w["W_dhat_J"] == pytest.approx(1 * DT)
    J = np.sum(np.abs(np.sum(f_h * v, axis=1))) * DT
    assert w["W_h_drive_J"] + w["W_h_brake_J"] == pytest.approx(J)


def test_eq6_fit_explains_an_eq6_field_and_not_a_vibration():
    t = np.arange(0, 9, DT)
    x = 0.1 * np.c_[np.cos(0.7 * t), np.sin(0.7 * t)]
    v = np.gradient(x, DT, axis=0)
    d = 20 * x + 4 * v + np.array([0.3, -0.2])
    assert eq6_fit_residual(x, v, d) < 1e-9
    vib = 1.5 * np.c_[np.sin(2 * np.pi * 40 * t), np.cos(2 * np.pi * 40 * t)]
    # the vibration is orthogonal to everything slow: what is left is its share of the total
    share = np.sqrt(np.sum(vib**2) / np.sum((d + vib) ** 2))
    assert eq6_fit_residual(x, v, d + vib) == pytest.approx(share, rel=0.02)


def test_lag_of_a_delayed_copy():
    t = np.arange(0, 10, DT)
    d = np.c_[np.sin(0.7 * t), np.cos(0.7 * t)]
    delayed = np.roll(d, 300, axis=0)  # d^(t) = d(t - 0.3 s)
    assert lag_s(d[1000:], delayed[1000:], DT) == pytest.approx(0.3, abs=0.011)
    assert lag_s(d, d, DT) == 0.0


def test_longest_run():
    assert longest_run(np.array([True, True, False, True, True, True, False])) == 3
    assert longest_run(np.array([False, False])) == 0
