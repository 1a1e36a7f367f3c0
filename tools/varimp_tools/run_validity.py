"""Whether a logged run counts: a run that ended in a safety reaction, or did not finish its task, is no
measurement of a paper's law. Pure functions of the run's arrays (varimp_tools.run_log) and the programs'
JSON summaries, so the tests can make any run invalid by hand.

A run is invalid when
- the controller latched a fault (telemetry fault_bits, the DBC's CtrlStatus.Faults table; the per-step
  status bits, CtrlStatus.Status, are apart: TANK_DEPLETED is reported by the door claims, not a fault);
- the controller refused the human's wrench (status WRENCH_BOUND) in any step: it then did not follow the hand;
- the controller refused joint states (bad frames or states the Panda cannot be in) or missed its
  deadline, by its summary;
- the plant braked (its watchdog or an E-stop) or latched a fault, by its summary or its ground truth;
- the controller stopped answering before the plant stopped (the telemetry ends early);
- the task did not finish (the runner's own test: the human's last pass, the door's target angle).
"""

import sys

import numpy as np

from varimp_tools import panda, protocol

DB = protocol.load_dbc()
FAULTS = protocol.values(DB, "CtrlStatus", "Faults")
WRENCH_BOUND = protocol.values(DB, "CtrlStatus", "Status")["WRENCH_BOUND"]
BAD_LIMITS = {v: k.lower().replace("_", " ") for k, v in protocol.values(DB, "CtrlStatus", "BadLimit").items()}
PLANT_STATES = {v: k.lower() for k, v in protocol.values(DB, "PlantStatus", "State").items()}
PLANT_STATE = protocol.values(DB, "PlantStatus", "State")
DQ_MAX_RAD_S = panda.DQ_MAX_RAD_S  # the Panda's rated joint speeds [rad/s] (declared/panda.toml)


def fault_names(bits):
    return protocol.bit_names(FAULTS, bits)


def joint_at(gt, row, arm="panda"):
    """The joint nearest its rated speed (the arm's: declared/<arm>.toml) at ground-truth row `row`, as text."""
    ratio = np.abs(gt["dq_rad_s"][row]) / panda.ARMS[arm]["dq_max_rad_s"]
    j = int(np.argmax(ratio))
    return (
        f"joint {j + 1} at {gt['dq_rad_s'][row][j]:+.2f} rad/s ({ratio[j]:.2f} x rated), "
        f"q {gt['q_rad'][row][j]:+.3f} rad"
    )


def check(tm, gt, at, ctrl, plant, finished=(True, ""), arm="panda"):
    """{"valid": bool, "invalid_reason": str | None, ...counts}. finished: (task done, what was not done); arm:
    whose rated speeds a reason measures a joint against (the simulated arm is the Panda)."""
    reasons = []
    latched = tm["fault_bits"].astype(np.int64)
    if np.any(latched):
        i = int(np.flatnonzero(latched)[0])
        step = int(tm["plant_step"][i])
        row = at[i] if at[i] >= 0 else int(np.searchsorted(gt["step"], step).clip(0, len(gt["step"]) - 1))
        where = (
            f"joint {int(tm['bad_joint'][i])} {BAD_LIMITS[int(tm['bad_limit'][i])]} in the state it was sent"
            if int(tm["bad_joint"][i])
            else joint_at(gt, row, arm)
        )
        reasons.append(f"controller latched {'+'.join(fault_names(latched[i]))} at plant step {step} ({where})")
    status = tm["status_bits"].astype(np.int64)
    refused = int(np.sum((status & WRENCH_BOUND) != 0))
    if refused:
        i = int(np.flatnonzero(status & WRENCH_BOUND)[0])
        f = np.linalg.norm(tm["O_F_human_N"], axis=1)
        reasons.append(
            f"controller refused the human wrench (WRENCH_BOUND) in {refused} steps from plant step "
            f"{int(tm['plant_step'][i])} (largest |f_h| {f.max():.1f} N)"
        )
    summary_faults = int(ctrl.get("faults", 0))
    if summary_faults and not np.any(latched):
        reasons.append(f"controller latched {'+'.join(fault_names(summary_faults))} (summary)")
    for key, what in (
        ("rejected", "CAN frames rejected"),
        ("implausible_states", "implausible joint states"),
        ("overruns", "deadline misses"),
    ):
        if int(ctrl.get(key, 0)) > 0:
            reasons.append(f"controller: {int(ctrl[key])} {what}")
    if int(plant.get("brake_step", -1)) >= 0:
        k = int(plant["brake_step"])
        rows = np.flatnonzero(gt["step"] == k)
        reasons.append(f"plant braked at step {k}" + (f" ({joint_at(gt, int(rows[0]), arm)})" if len(rows) else ""))
    bad_state = np.isin(gt["plant_state"], (PLANT_STATE["BRAKING"], PLANT_STATE["FAULT"]))
    if np.any(bad_state) and int(plant.get("brake_step", -1)) < 0:
        i = int(np.flatnonzero(bad_state)[0])
        reasons.append(f"plant {PLANT_STATES[int(gt['plant_state'][i])]} at step {int(gt['step'][i])}")
    if int(plant.get("faults", 0)) or np.any(gt["fault_bits"]):
        reasons.append(
            f"plant fault bits {int(plant.get('faults', 0)) | int(np.bitwise_or.reduce(gt['fault_bits'])):#x}"
        )
    answered = at[at >= 0]
    last_gt = int(gt["step"][-1])
    if not len(answered) or int(gt["step"][answered.max()]) < last_gt - 2:
        upto = int(gt["step"][answered.max()]) if len(answered) else -1
        reasons.append(f"controller stopped answering after plant step {upto} of {last_gt}")
    done, not_done = finished
    if not done:
        reasons.append(f"task not finished: {not_done}")
    return {
        "valid": not reasons,
        "invalid_reason": "; ".join(reasons) if reasons else None,
        "wrench_refused_steps": refused,
    }


def exit_code(tool, runs, allow):
    """runs: [(name, record with "valid" and "invalid_reason")]. Names every invalid run on stderr; 1 when there is
    one and invalid runs are not allowed (--allow-invalid), else 0."""
    bad = [(n, r) for n, r in runs if not r["valid"]]
    for n, r in bad:
        print(f"{tool}: invalid run {n}: {r['invalid_reason']}", file=sys.stderr)
    if bad and not allow:
        print(f"{tool}: {len(bad)} of {len(runs)} runs invalid (--allow-invalid to go on)", file=sys.stderr)
        return 1
    return 0
