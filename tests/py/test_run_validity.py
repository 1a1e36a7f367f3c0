"""A run's validity (tools/varimp_tools/run_validity.py) on hand-made logs and summaries: a healthy run
counts; a latched fault, a refused wrench, rejected states, a brake, a controller that stopped answering or an
unfinished task each make it invalid, with a reason naming what, where and (for a joint) how fast."""

import numpy as np

from varimp_tools import protocol
from varimp_tools import run_validity as rv

FAULT = protocol.values(rv.DB, "CtrlStatus", "Faults")  # the DBC's tables, as the firmware's enums
STATUS = protocol.values(rv.DB, "CtrlStatus", "Status")
LIMIT = protocol.values(rv.DB, "CtrlStatus", "BadLimit")

N = 100
HEALTHY_CTRL = {"rejected": 0, "implausible_states": 0, "overruns": 0, "faults": 0}
HEALTHY_PLANT = {"brake_step": -1, "faults": 0}


def logs(n=N):
    tm = {
        "fault_bits": np.zeros(n, np.int64),
        "status_bits": np.zeros(n, np.int64),
        "plant_step": np.arange(n),
        "O_F_human_N": np.zeros((n, 3)),
        "bad_joint": np.zeros(n, np.int64),
        "bad_limit": np.zeros(n, np.int64),
    }
    gt = {
        "step": np.arange(n),
        "plant_state": np.ones(n, np.int64),
        "fault_bits": np.zeros(n, np.int64),
        "q_rad": np.zeros((n, 7)),
        "dq_rad_s": np.zeros((n, 7)),
    }
    return tm, gt, np.arange(n)


def test_healthy_run_is_valid_and_tank_cuts_do_not_count():
    tm, gt, at = logs()
    tm["status_bits"][40:50] = STATUS["TANK_DEPLETED"]  # the tank's per-step cut
    r = rv.check(tm, gt, at, HEALTHY_CTRL, HEALTHY_PLANT)
    assert r == {"valid": True, "invalid_reason": None, "wrench_refused_steps": 0}


def test_latched_fault_names_the_fault_step_joint_and_speed():
    tm, gt, at = logs()
    tm["fault_bits"][60:] = FAULT["STATE_INVALID"]  # from step 60
    gt["dq_rad_s"][60, 5] = 5.3  # joint 6 at 5.3 rad/s (2.03 x its rated 2.61)
    r = rv.check(tm, gt, at, {**HEALTHY_CTRL, "rejected": 20, "faults": FAULT["STATE_INVALID"]}, HEALTHY_PLANT)
    assert not r["valid"]
    assert (
        "STATE_INVALID at plant step 60" in r["invalid_reason"]
        and "joint 6 at +5.30 rad/s (2.03 x rated)" in r["invalid_reason"]
    )
    assert "20 CAN frames rejected" in r["invalid_reason"]


def test_an_implausible_state_is_named_by_the_joint_and_limit_the_controller_reported():
    tm, gt, at = logs()
    tm["fault_bits"][30:] = FAULT["STATE_IMPLAUSIBLE"]
    tm["bad_joint"][30:], tm["bad_limit"][30:] = 6, LIMIT["SPEED"]
    r = rv.check(
        tm, gt, at, {**HEALTHY_CTRL, "implausible_states": 1, "faults": FAULT["STATE_IMPLAUSIBLE"]}, HEALTHY_PLANT
    )
    assert not r["valid"]
    assert "STATE_IMPLAUSIBLE at plant step 30 (joint 6 speed in the state it was sent)" in r["invalid_reason"]
    assert "1 implausible joint states" in r["invalid_reason"]


def test_refused_wrench_brake_silence_and_unfinished_task_each_invalidate():
    tm, gt, at = logs()
    tm["status_bits"][10:13] = STATUS["WRENCH_BOUND"]
    tm["O_F_human_N"][11] = [70.0, 0, 0]
    r = rv.check(tm, gt, at, HEALTHY_CTRL, HEALTHY_PLANT)
    assert (
        not r["valid"]
        and r["wrench_refused_steps"] == 3
        and "3 steps from plant step 10 (largest |f_h| 70.0 N)" in r["invalid_reason"]
    )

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


def test_a_reason_measures_the_joint_against_the_arm_s_rated_speed():
    tm, gt, at = logs()
    gt["dq_rad_s"][80] = [0, 0, 0, 0, 5.22, 0, 0]  # joint 5: twice the Panda's 2.61 rad/s, about the FR3's 5.26
    r = rv.check(tm, gt, at, HEALTHY_CTRL, {**HEALTHY_PLANT, "brake_step": 80})
    assert "joint 5 at +5.22 rad/s (2.00 x rated)" in r["invalid_reason"], r
    r = rv.check(tm, gt, at, HEALTHY_CTRL, {**HEALTHY_PLANT, "brake_step": 80}, arm="fr3")
    assert "joint 5 at +5.22 rad/s (0.99 x rated)" in r["invalid_reason"], r
