"""What one cell of the fault study measured (fault_study), and the Colgate-Schenkel passivity bound it is held
against.

Colgate and Schenkel (1997): a sampled impedance K + B (z - 1) / (T z) coupled to a mass with physical damping b is
passive iff  b > T / (2 (1 - cos wT)) Re{(1 - e^{-jwT}) H(e^{jwT})}  for every w in (0, pi/T], which for H as
written is b > K T / 2 + |B|. A state delayed by n samples multiplies H by z^{-n} (required_damping computes the
bound then, on a grid of w)."""

import math
import subprocess

import numpy as np

from varimp_tools import locations, protocol
from varimp_tools.experiments.door_analysis import opened_angle

DT_S = 1e-3
_W = np.linspace(1e-4, math.pi, 20000)  # wT over (0, pi]


def required_damping(K, B, T, n=0):
    """The physical damping [Ns/m] a sampled K [N/m], B [Ns/m] at period T [s] needs for passivity, its state n
    samples old."""
    z_inv = np.exp(-1j * _W)
    H = (K + B * (1 - z_inv) / T) * z_inv**n
    return float(np.max(T / (2 * (1 - np.cos(_W))) * np.real((1 - z_inv) * H)))


def stiffness_bound(b, T, n=0):
    """The largest K [N/m] the bound allows for a physical damping b [Ns/m] (no virtual damping), n samples late."""
    return b / required_damping(1.0, 0.0, T, n)


def math_probe(what, q, *flags):
    """varimp_math's answer for one posture (the firmware's own kinematics and dynamics), as an array."""
    r = subprocess.run(
        [str(locations.program("varimp_math")), what, *flags],
        input=" ".join(repr(float(x)) for x in q) + "\n",
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    return np.array(r.stdout.split(), float)


def joint_delay_limits_ms(q, D_trans, D_rot):
    """Per joint, the delay at which the controller's damping, acting on a state that old, stops damping the joint's
    own inertia: a damper c on an inertia I fed a velocity tau old, I dv/dt = -c v(t - tau), is stable iff
    c tau / I < pi / 2 (Hayes), so tau* = (pi / 2) I / c, with I = M_jj and c = (J^T diag(D_trans, D_rot) J)_jj at
    posture q (the Cartesian damping the controller ran, as joint damping; coupling and the nullspace term left
    out) [ms]."""
    J = math_probe("jacobian", q, "--tcp").reshape(6, 7)
    M = math_probe("mass", q).reshape(7, 7)
    D = np.zeros((6, 6))
    D[:3, :3], D[3:, 3:] = D_trans, D_rot
    c = np.diag(J.T @ D @ J)
    return [1e3 * math.pi / 2 * M[j, j] / c[j] if c[j] > 0 else math.inf for j in range(7)]


def _mean_matrix(rows):
    m = np.asarray(rows, float).reshape(-1, 3, 3)
    return np.mean(0.5 * (m + m.transpose(0, 2, 1)), axis=0)


def _bits(db, message, value):
    return protocol.bit_names(protocol.values(db, message, "Faults"), int(value or 0))


def _largest_eig(rows):
    """The mean over rows of each 3 x 3 (row-major 9) matrix's largest eigenvalue (its symmetric part)."""
    m = np.asarray(rows, float).reshape(-1, 3, 3)
    return float(np.mean(np.linalg.eigvalsh(0.5 * (m + m.transpose(0, 2, 1)))[:, -1])) if len(m) else math.nan


def cell_metrics(cell, run):
    """The cell's safety reaction, passivity and outcome; run is (tm, gt, at) from its logs, or None."""
    db = protocol.load_dbc()
    plant, ctrl = cell.plant or {}, cell.ctrl or {}
    m = {
        "braked_at_s": DT_S * plant["brake_step"] if plant.get("brake_step", -1) >= 0 else None,
        "plant_faults": _bits(db, "PlantStatus", plant.get("faults")),
        "ctrl_faults": _bits(db, "CtrlStatus", ctrl.get("faults")),
        "frames_lost": int(plant.get("fault_dropped", 0)) + int(ctrl.get("fault_dropped", 0)),
        "steps": int(plant.get("steps", 0)),
        "commands": int(plant.get("commands", 0)),
    }
    if run is None:
        return m
    tm, gt, at = run
    dq, tau = np.asarray(gt["dq_rad_s"]), np.asarray(gt["tau_cmd_Nm"])
    power = np.sum(tau * dq, axis=1)
    m["port_energy_J"] = float(np.sum(power) * DT_S)  # what the motors put into the arm, net
    m["port_energy_peak_J"] = float(np.max(np.cumsum(power) * DT_S)) if len(power) else 0.0
    m["max_tcp_speed_m_s"] = float(np.max(np.linalg.norm(np.asarray(gt["O_v_TCP"])[:, :3], axis=1)))
    answered = at >= 0
    m["K_trans_N_m"] = _largest_eig(np.asarray(tm["K_trans_N_m"])[answered])
    m["D_trans_Ns_m"] = _largest_eig(np.asarray(tm["D_trans_Ns_m"])[answered])
    m["D_trans_mean"] = _mean_matrix(np.asarray(tm["D_trans_Ns_m"])[answered]).tolist()
    m["D_rot_mean"] = _mean_matrix(np.asarray(tm["D_rot_Nms_rad"])[answered]).tolist()
    m["q0_rad"] = np.asarray(gt["q_rad"])[0].tolist()
    if cell.study == "door":
        depleted = protocol.values(db, "CtrlStatus", "Status")["TANK_DEPLETED"]
        m["tank_min_J"] = float(np.min(tm["tank_energy_J"])) if len(tm["tank_energy_J"]) else math.nan
        m["tank_depleted_steps"] = int(np.count_nonzero(np.asarray(tm["status_bits"]) & depleted))
        m["opened_deg"] = math.degrees(opened_angle(tm, gt, at))
    else:
        err = np.asarray(gt["O_p_TCP_m"]) - np.asarray(gt["O_p_human_target_m"])
        m["tracking_rms_m"] = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
    return m
