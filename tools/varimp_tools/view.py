"""varimp-view: a run in rerun's 3D viewer, live from LCM or from the LCM logs of a run.

  varimp-view --log out/door/case1.telemetry.lcmlog out/door/case1.ground_truth.lcmlog [--scene FILE] [--save OUT.rrd]
  varimp-view --lcm udpm://239.255.76.67:7667?ttl=0 [--save OUT.rrd]     (live; Ctrl-C ends)

Without --save it opens the rerun viewer (a display is needed); with --save it writes a .rrd recording that
`rerun OUT.rrd` opens later. On the timelines "step" (the plant's step k) and "sim_time" (k x 1 ms; logs), in the
robot base frame O:
  world/robot/<link>     the Panda drawn from its URDF's visual geometry, posed by the ground truth's q
  world/tcp, world/tcp_desired, world/paths/*   the TCP, its target, and their whole paths (logs)
  world/stiffness        the translational stiffness K at the TCP as an ellipsoid: half-axes along K's
                         eigenvectors, 1 cm per 200 N/m of eigenvalue (STIFFNESS_M_PER_N_M)
  world/force/human, /contact, /disturbance   arrows from the TCP, 1 cm per 2 N (FORCE_M_PER_N)
  world/door             the door panel at its angle (with --scene of a door), or world/surface (contact scenes)
  series/...             tank energy, |position error|, learned disturbance, fault and status bits
"""

import argparse
import pathlib
import signal
import sys
import time

import numpy as np

from varimp_tools import add_version, config_keys, panda, run_log
from varimp_tools.view_geometry import (  # noqa: F401  (re-exported: view.Urdf, view.stiffness_ellipsoid, ...)
    FORCE_M_PER_N,
    STIFFNESS_M_PER_N_M,
    Urdf,
    default_urdf,
    log_robot_geometry,
    origin,
    quat_xyzw,
    rpy_matrix,
    stiffness_ellipsoid,
)


def log_ground_truth(rec, urdf, gt, scene):
    """gt: the ground truth's arrays (varimp_tools.run_log), one sample per step on the "step" timeline."""
    import rerun as rr

    idx = [
        rr.TimeColumn("step", sequence=gt["step"]),
        rr.TimeColumn("sim_time", duration=gt["step"] * panda.CONTROL_PERIOD_S),
    ]
    n = len(gt["step"])
    ones = np.ones(n, int)
    poses = urdf.poses(gt["q_rad"])
    for link in urdf.visuals:
        rec.send_columns(
            f"world/robot/{link}",
            indexes=idx,
            columns=rr.Transform3D.columns(  # quaternions: rerun
                translation=poses[link][:, :3, 3], quaternion=quat_xyzw(poses[link][:, :3, :3])
            ),
        )  # encodes mat3x3 per row
    p = gt["O_p_TCP_m"]
    rec.send_columns("world/tcp", indexes=idx, columns=rr.Points3D.columns(positions=p).partition(ones))
    for name, field in (("human", "O_W_human"), ("contact", "O_W_contact"), ("disturbance", "O_W_disturbance")):
        rec.send_columns(
            f"world/force/{name}",
            indexes=idx,
            columns=rr.Arrows3D.columns(origins=p, vectors=gt[field][:, :3] * FORCE_M_PER_N).partition(ones),
        )
    rec.log("world/paths/tcp", rr.LineStrips3D([p], colors=[(40, 160, 255)]), static=True)
    door = (scene or {}).get("door")
    if door is not None:
        # the scene's hinge: the controller's nominal one, offset
        nominal = config_keys.default("ctrl_config", "door", "hinge_m")
        offset = door.get("hinge_offset_m", config_keys.default("scene", "door", "hinge_offset_m"))
        hinge = np.array(nominal) + np.array(offset)
        R = door.get("radius_m", config_keys.default("scene", "door", "radius_m"))
        angle = gt["door_angle_rad"]
        # the panel from the hinge through the closed handle at hinge + (0, -R), opening towards -x: a turn
        # of -angle about z (quaternion xyzw (0, 0, sin(-angle/2), cos(-angle/2)))
        centres = np.c_[hinge[0] - 0.5 * R * np.sin(angle), hinge[1] - 0.5 * R * np.cos(angle), np.full(n, 0.40)]
        quats = np.c_[np.zeros(n), np.zeros(n), -np.sin(0.5 * angle), np.cos(0.5 * angle)]
        rec.send_columns(
            "world/door",
            indexes=idx,
            columns=rr.Boxes3D.columns(
                centers=centres, half_sizes=np.tile([0.01, 0.5 * R, 0.40], (n, 1)), quaternions=quats
            ).partition(ones),
        )


def log_telemetry(rec, tm):
    """tm: the telemetry's arrays, on the ground truth's "step" timeline (plant_step)."""
    import rerun as rr

    idx = [
        rr.TimeColumn("step", sequence=tm["plant_step"]),
        rr.TimeColumn("sim_time", duration=tm["plant_step"] * panda.CONTROL_PERIOD_S),
    ]
    pd, p = tm["O_p_EE_d_m"], tm["O_p_EE_m"]
    ones = np.ones(len(p), int)
    rec.send_columns("world/tcp_desired", indexes=idx, columns=rr.Points3D.columns(positions=pd).partition(ones))
    half, quat = stiffness_ellipsoid(tm["K_trans_N_m"])
    rec.send_columns(
        "world/stiffness",
        indexes=idx,
        columns=rr.Ellipsoids3D.columns(centers=p, half_sizes=half, quaternions=quat).partition(ones),
    )
    rec.log("world/paths/tcp_desired", rr.LineStrips3D([pd], colors=[(255, 140, 0)]), static=True)
    series = {
        "series/tank_J": tm["tank_energy_J"],
        "series/position_error_m": np.linalg.norm(tm["e_pos_m"], axis=1),
        "series/fault_bits": tm["fault_bits"],
        "series/status_bits": tm["status_bits"],
    }
    for axis in range(3):
        series[f"series/learned_disturbance_N/{'xyz'[axis]}"] = tm["O_d_hat_N"][:, axis]
    for path, values in series.items():
        rec.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))


def record(logs, out_rrd=None, scene=None, urdf_path=None, spawn=False):
    """A recording of the run in these LCM logs: saved to out_rrd, or shown in a spawned viewer.
    Returns {"telemetry": n, "ground_truth": n} messages logged."""
    import rerun as rr

    data = run_log.read_logs(logs)
    if all(v is None for v in data.values()):  # before anything is written
        raise run_log.LogError(f"no varimp telemetry or ground truth in {' '.join(map(str, logs))}")
    rec = rr.RecordingStream("varimp")  # its own stream, not the global one: runners record from threads
    if out_rrd:
        rec.save(str(out_rrd))
    elif spawn:
        rec.spawn()
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    urdf = Urdf(urdf_path or default_urdf())
    log_robot_geometry(rec, urdf)
    if data["ground_truth"] is not None:
        log_ground_truth(rec, urdf, data["ground_truth"], scene)
    if data["telemetry"] is not None:
        log_telemetry(rec, data["telemetry"])
    rec.disconnect()  # flushes the file sink
    return {k: 0 if v is None else len(v["utime_us"]) for k, v in data.items()}


def live(url, out_rrd, urdf_path):
    """Streams LCM traffic into the viewer (or out_rrd) until Ctrl-C."""
    import lcm
    import rerun as rr

    from varimp import ground_truth_t, telemetry_t

    rec = rr.RecordingStream("varimp")
    if out_rrd:
        rec.save(str(out_rrd))
    else:
        rec.spawn()
    urdf = Urdf(urdf_path or default_urdf())
    log_robot_geometry(rec, urdf)
    lc = lcm.LCM(url)

    def on_gt(_, data):
        m = ground_truth_t.decode(data)
        rec.set_time("step", sequence=m.step)
        for link, P in urdf.poses(m.q_rad).items():
            if link in urdf.visuals:
                rec.log(f"world/robot/{link}", rr.Transform3D(translation=P[:3, 3], mat3x3=P[:3, :3]))
        rec.log("world/tcp", rr.Points3D([m.O_p_TCP_m]))
        rec.log(
            "world/force/human", rr.Arrows3D(origins=[m.O_p_TCP_m], vectors=[np.array(m.O_W_human[:3]) * FORCE_M_PER_N])
        )

    def on_tm(_, data):
        m = telemetry_t.decode(data)
        rec.set_time("step", sequence=m.plant_step)
        rec.log("world/tcp_desired", rr.Points3D([m.O_p_EE_d_m]))
        h, q = stiffness_ellipsoid(m.K_trans_N_m)
        rec.log("world/stiffness", rr.Ellipsoids3D(centers=[m.O_p_EE_m], half_sizes=[h], quaternions=[q]))
        rec.log("series/tank_J", rr.Scalars(m.tank_energy_J))
        rec.log("series/position_error_m", rr.Scalars(float(np.linalg.norm(m.e_pos_m))))
        rec.log("series/fault_bits", rr.Scalars(float(m.fault_bits)))

    # a deep queue: the 1 kHz streams arrive faster than one message is drawn; LCM's default (30) drops them
    for sub in (lc.subscribe("VARIMP_GROUND_TRUTH", on_gt), lc.subscribe("VARIMP_TELEMETRY", on_tm)):
        sub.set_queue_capacity(100000)
    print(f"varimp-view: listening on {url}", file=sys.stderr, flush=True)  # subscribed: what comes now is kept
    # Ctrl-C (or SIGTERM) ends it; a signal inside LCM's wait surfaces as OSError (EINTR), not as
    # KeyboardInterrupt, so the handler only sets a flag and the loop ends on it
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    while not stop:
        try:
            lc.handle_timeout(100)
        except OSError:
            time.sleep(0.01)  # Python runs a pending signal's handler between bytecodes: let it set the flag
            if not stop:
                raise
    # what arrived before the signal is kept: draw what is still queued (a slow viewer lags the stream),
    # for at most 10 s when the traffic goes on
    end = time.monotonic() + 10.0
    while time.monotonic() < end:
        try:
            if lc.handle_timeout(0) <= 0:
                break
        except OSError:
            continue
    rec.disconnect()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--log", nargs="+", metavar="FILE", help="LCM log files of one run (telemetry, ground truth)")
    src.add_argument("--lcm", metavar="URL", help="live LCM traffic, e.g. udpm://239.255.76.67:7667?ttl=0")
    ap.add_argument("--save", metavar="OUT.rrd", help="write a recording instead of opening the viewer")
    ap.add_argument("--scene", metavar="FILE", help="the run's scene (TOML): draws the door panel")
    ap.add_argument("--urdf", metavar="FILE", help="the robot (default: the project's panda.urdf)")
    a = ap.parse_args(argv)
    if a.save and not a.save.endswith(".rrd"):
        ap.error(f"--save needs a .rrd file name, got {a.save!r}")
    scene = None
    if a.scene:
        import tomllib

        try:
            scene = tomllib.loads(pathlib.Path(a.scene).read_text())
        except (OSError, tomllib.TOMLDecodeError) as e:
            print(f"varimp-view: {a.scene}: {e}", file=sys.stderr)
            return 1
    if a.lcm:
        live(a.lcm, a.save, a.urdf)
        return 0
    for p in a.log:
        if not pathlib.Path(p).is_file():
            print(f"varimp-view: {p}: no such file", file=sys.stderr)
            return 1
    try:
        counts = record(a.log, a.save, scene, a.urdf, spawn=not a.save)
    except run_log.LogError as e:
        print(f"varimp-view: {e}", file=sys.stderr)
        return 1
    print(
        f"varimp-view: {counts['telemetry']} telemetry and {counts['ground_truth']} ground-truth steps"
        + (f" in {a.save}" if a.save else "")
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
