"""A run's validity (tools/varimp_tools/run_validity.py) on hand-made logs and summaries: a healthy run
counts; a latched fault, a refused wrench, rejected states, a brake, a controller that stopped answering or an
unfinished task each make it invalid, with a reason naming what, where and (for a joint) how fast."""
import numpy as np

from varimp_tools import run_validity as rv

N = 100
HEALTHY_CTRL = {"rejected": 0, "implausible_states": 0, "overruns": 0, "faults": 0}
HEALTHY_PLANT = {"brake_step": -1, "faults": 0}


def logs(n=N):
    tm = {"fault_bits": np.zeros(n, np.int64), "plant_step": np.arange(n), "O_F_human_N": np.zeros((n, 3))}
    gt = {"step": np.arange(n), "plant_state": np.ones(n, np.int64), "fault_bits": np.zeros(n, np.int64),
          "q_rad": np.zeros((n, 7)), "dq_rad_s": np.zeros((n, 7))}
    return tm, gt, np.arange(n)


def test_healthy_run_is_valid_and_tank_cuts_do_not_count():
    tm, gt, at = logs()
    tm["fault_bits"][40:50] = 1 << 5   # TANK_DEPLETED: the tank's per-step cut
    r = rv.check(tm, gt, at, HEALTHY_CTRL, HEALTHY_PLANT)
    assert r == {"valid": True, "invalid_reason": None, "wrench_refused_steps": 0}


def test_latched_fault_names_the_fault_step_joint_and_speed():
    tm, gt, at = logs()
    tm["fault_bits"][60:] = 1 << 3      # STATE_INVALID from step 60
    gt["dq_rad_s"][60, 5] = 5.3         # joint 6 at 5.3 rad/s (2.03 x its rated 2.61)
    r = rv.check(tm, gt, at, {**HEALTHY_CTRL, "implausible_states": 20, "faults": 1 << 3}, HEALTHY_PLANT)
    assert not r["valid"]
    assert "STATE_INVALID at plant step 60" in r["invalid_reason"] and "joint 6 at +5.30 rad/s (2.03 x rated)" in r["invalid_reason"]
    assert "20 implausible joint states refused" in r["invalid_reason"]


def test_refused_wrench_brake_silence_and_unfinished_task_each_invalidate():
    tm, gt, at = logs()
    tm["fault_bits"][10:13] = 1 << 4
    tm["O_F_human_N"][11] = [70.0, 0, 0]
    r = rv.check(tm, gt, at, HEALTHY_CTRL, HEALTHY_PLANT)
    assert not r["valid"] and r["wrench_refused_steps"] == 3 and "3 steps from plant step 10 (largest |f_h| 70.0 N)" in r["invalid_reason"]

    tm, gt, at = logs()
    gt["plant_state"][80:] = 2
    r = rv.check(tm, gt, at, HEALTHY_CTRL, {**HEALTHY_PLANT, "brake_step": 80})
    assert not r["valid"] and "plant braked at step 80" in r["invalid_reason"]

    tm, gt, _ = logs()
    at = np.arange(N)
    tm = {k: v[:50] for k, v in tm.items()}
    r = rv.check(tm, gt, at[:50], HEALTHY_CTRL, HEALTHY_PLANT)
    assert not r["valid"] and "stopped answering after plant step 49 of 99" in r["invalid_reason"]

    tm, gt, at = logs()
    r = rv.check(tm, gt, at, HEALTHY_CTRL, HEALTHY_PLANT, (False, "the door at 41.0 deg of 60"))
    assert not r["valid"] and r["invalid_reason"] == "task not finished: the door at 41.0 deg of 60"

    tm, gt, at = logs()
    r = rv.check(tm, gt, at, {**HEALTHY_CTRL, "overruns": 3}, HEALTHY_PLANT)
    assert not r["valid"] and "3 deadline misses" in r["invalid_reason"]
