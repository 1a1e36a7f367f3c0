"""varimp-view: a run in rerun's 3D viewer, live from LCM or from the LCM logs of a run.

  varimp-view --log out/door/case1.telemetry.lcmlog out/door/case1.ground_truth.lcmlog [--scene FILE] [--save OUT.rrd]
  varimp-view --lcm udpm://239.255.76.67:7667?ttl=0 [--save OUT.rrd]     (live; Ctrl-C ends)

Without --save it opens the rerun viewer (a display is needed); with --save it writes a .rrd recording that
`rerun OUT.rrd` opens later. On the timeline "step" (the plant's step k, 1 ms each), in the robot base frame O:
  world/robot/<link>     the Panda drawn from its URDF's visual geometry, posed by the ground truth's q
  world/tcp, world/tcp_desired, world/paths/*   the TCP, its target, and their whole paths (logs)
  world/stiffness        the translational stiffness K at the TCP as an ellipsoid: half-axes along K's
                         eigenvectors, 1 cm per 200 N/m of eigenvalue (STIFFNESS_M_PER_N_M)
  world/force/human, /contact, /disturbance   arrows from the TCP, 1 cm per 2 N (FORCE_M_PER_N)
  world/door             the door panel at its angle (with --scene of a door), or world/surface (contact scenes)
  series/...             tank energy, |position error|, learned disturbance, fault and status bits
"""
import argparse
import math
import pathlib
import signal
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np

from varimp_tools import add_version

ROOT = pathlib.Path(__file__).resolve().parents[2]
STIFFNESS_M_PER_N_M = 0.01 / 200.0
FORCE_M_PER_N = 0.01 / 2.0
CHANNELS = {"VARIMP_TELEMETRY": "telemetry", "VARIMP_GROUND_TRUTH": "ground_truth"}


def default_urdf():
    for p in (ROOT / "sim_plant" / "models" / "panda.urdf", pathlib.Path(sys.prefix) / "share" / "varimp" / "models" / "panda.urdf"):
        if p.exists():
            return p
    return ROOT / "sim_plant" / "models" / "panda.urdf"


def rpy_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def origin(el):
    o = el.find("origin") if el is not None else None
    xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
    rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rpy_matrix(rpy), xyz
    return T


class Urdf:
    """The serial chain of a URDF (revolute joints about z, fixed joints) and each link's visual geometry."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.visuals = {}  # link -> [(T_link_visual, kind, dims)]
        for link in root.findall("link"):
            for v in link.findall("visual"):
                g = v.find("geometry")[0]
                dims = {k: float(x) if " " not in x else [float(y) for y in x.split()] for k, x in g.attrib.items()}
                self.visuals.setdefault(link.get("name"), []).append((origin(v), g.tag, dims))
        self.joints = [(j.get("type"), j.find("parent").get("link"), j.find("child").get("link"), origin(j))
                       for j in root.findall("joint")]
        self.base = root.findall("link")[0].get("name")

    def poses(self, q):
        """{link: 4x4 pose in O} for joint angles q (the revolute joints in file order)."""
        T = {self.base: np.eye(4)}
        k = 0
        for typ, parent, child, T_pj in self.joints:
            Tj = T[parent] @ T_pj
            if typ == "revolute":
                c, s = math.cos(q[k]), math.sin(q[k])
                Tj = Tj @ np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
                k += 1
            T[child] = Tj
        return T


def quat_xyzw(R):
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(R).as_quat()


def log_robot_geometry(rr, urdf):
    """Each link's visuals, once (static), in the link's own entity frame."""
    for link, vis in urdf.visuals.items():
        for i, (T, kind, d) in enumerate(vis):
            path = f"world/robot/{link}/visual{i}"
            rr.log(path, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
            if kind == "cylinder":
                rr.log(path + "/shape", rr.Cylinders3D(lengths=[d["length"]], radii=[d["radius"]], colors=[(200, 200, 210)]), static=True)
            elif kind == "sphere":
                rr.log(path + "/shape", rr.Ellipsoids3D(half_sizes=[[d["radius"]] * 3], colors=[(200, 200, 210)], fill_mode="solid"), static=True)
            elif kind == "box":
                rr.log(path + "/shape", rr.Boxes3D(sizes=[d["size"]], colors=[(120, 120, 130)], fill_mode="solid"), static=True)


def stiffness_ellipsoid(K3):
    """Half-sizes [m] and rotation (xyzw) of K's ellipsoid: eigenvalues times STIFFNESS_M_PER_N_M."""
    S = 0.5 * (np.asarray(K3).reshape(3, 3) + np.asarray(K3).reshape(3, 3).T)
    w, V = np.linalg.eigh(S)
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    return np.clip(w, 0.0, None) * STIFFNESS_M_PER_N_M, quat_xyzw(V)


def read_logs(paths):
    import lcm
    from varimp import ground_truth_t, telemetry_t
    types = {"telemetry": telemetry_t, "ground_truth": ground_truth_t}
    got = {"telemetry": [], "ground_truth": []}
    for p in paths:
        for ev in lcm.EventLog(str(p), "r"):
            key = CHANNELS.get(ev.channel)
            if key:
                got[key].append(types[key].decode(ev.data))
    return got


def log_ground_truth(rr, urdf, gt, scene):
    steps = np.array([m.step for m in gt], dtype=np.int64)
    idx = [rr.TimeColumn("step", sequence=steps)]
    poses = [urdf.poses(m.q_rad) for m in gt]
    for link in urdf.visuals:
        rr.send_columns(f"world/robot/{link}", indexes=idx, columns=rr.Transform3D.columns(
            translation=np.array([P[link][:3, 3] for P in poses]), mat3x3=np.array([P[link][:3, :3] for P in poses])))
    p = np.array([m.O_p_TCP_m for m in gt])
    rr.send_columns("world/tcp", indexes=idx, columns=rr.Points3D.columns(positions=p).partition(np.ones(len(p), int)))
    for name, field in (("human", "O_W_human"), ("contact", "O_W_contact"), ("disturbance", "O_W_disturbance")):
        f = np.array([getattr(m, field)[:3] for m in gt]) * FORCE_M_PER_N
        rr.send_columns(f"world/force/{name}", indexes=idx, columns=rr.Arrows3D.columns(origins=p, vectors=f).partition(np.ones(len(p), int)))
    rr.log("world/paths/tcp", rr.LineStrips3D([p], colors=[(40, 160, 255)]), static=True)
    door = (scene or {}).get("door")
    if door is not None:
        hinge = np.array(door.get("hinge_m", [0.4635, 0.30]))[:2] + np.array(door.get("hinge_offset_m", [0.0, 0.0]))
        R = door.get("radius_m", 0.30)
        angle = np.array([m.door_angle_rad for m in gt])
        # the panel from the hinge through the closed handle at hinge + (0, -R), opening towards -x
        centres = np.c_[hinge[0] - 0.5 * R * np.sin(angle), hinge[1] - 0.5 * R * np.cos(angle), np.full(len(angle), 0.40)]
        quats = np.array([quat_xyzw(rpy_matrix([0, 0, -a])) for a in angle])
        rr.send_columns("world/door", indexes=idx, columns=rr.Boxes3D.columns(
            centers=centres, half_sizes=np.tile([0.01, 0.5 * R, 0.40], (len(angle), 1)), quaternions=quats).partition(np.ones(len(angle), int)))


def log_telemetry(rr, tm):
    steps = np.array([m.plant_step for m in tm], dtype=np.int64)
    idx = [rr.TimeColumn("step", sequence=steps)]
    pd = np.array([m.O_p_EE_d_m for m in tm])
    p = np.array([m.O_p_EE_m for m in tm])
    ones = np.ones(len(tm), int)
    rr.send_columns("world/tcp_desired", indexes=idx, columns=rr.Points3D.columns(positions=pd).partition(ones))
    ell = [stiffness_ellipsoid(m.K_trans_N_m) for m in tm]
    rr.send_columns("world/stiffness", indexes=idx, columns=rr.Ellipsoids3D.columns(
        centers=p, half_sizes=np.array([h for h, _ in ell]), quaternions=np.array([q for _, q in ell])).partition(ones))
    rr.log("world/paths/tcp_desired", rr.LineStrips3D([pd], colors=[(255, 140, 0)]), static=True)
    series = {"series/tank_J": [m.tank_energy_J for m in tm],
              "series/position_error_m": [float(np.linalg.norm(m.e_pos_m)) for m in tm],
              "series/fault_bits": [float(m.fault_bits) for m in tm],
              "series/status_bits": [float(m.status_bits) for m in tm]}
    for axis in range(3):
        series[f"series/learned_disturbance_N/{'xyz'[axis]}"] = [m.O_d_hat_N[axis] for m in tm]
    for path, values in series.items():
        rr.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=np.array(values, dtype=float)))


def record(logs, out_rrd=None, scene=None, urdf_path=None, spawn=False):
    """A recording of the run in these LCM logs: saved to out_rrd, or shown in a spawned viewer.
    Returns {"telemetry": n, "ground_truth": n} messages logged."""
    import rerun as rr
    data = read_logs(logs)
    rr.init("varimp", spawn=spawn)
    if out_rrd:
        rr.save(str(out_rrd))
    rr.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    urdf = Urdf(urdf_path or default_urdf())
    log_robot_geometry(rr, urdf)
    if data["ground_truth"]:
        log_ground_truth(rr, urdf, data["ground_truth"], scene)
    if data["telemetry"]:
        log_telemetry(rr, data["telemetry"])
    rr.disconnect()  # flushes the file sink
    return {k: len(v) for k, v in data.items()}


def live(url, out_rrd, urdf_path):
    """Streams LCM traffic into the viewer (or out_rrd) until Ctrl-C."""
    import lcm
    import rerun as rr
    from varimp import ground_truth_t, telemetry_t
    rr.init("varimp", spawn=out_rrd is None)
    if out_rrd:
        rr.save(str(out_rrd))
    urdf = Urdf(urdf_path or default_urdf())
    log_robot_geometry(rr, urdf)
    lc = lcm.LCM(url)

    def on_gt(_, data):
        m = ground_truth_t.decode(data)
        rr.set_time("step", sequence=m.step)
        for link, P in urdf.poses(m.q_rad).items():
            if link in urdf.visuals:
                rr.log(f"world/robot/{link}", rr.Transform3D(translation=P[:3, 3], mat3x3=P[:3, :3]))
        rr.log("world/tcp", rr.Points3D([m.O_p_TCP_m]))
        rr.log("world/force/human", rr.Arrows3D(origins=[m.O_p_TCP_m], vectors=[np.array(m.O_W_human[:3]) * FORCE_M_PER_N]))

    def on_tm(_, data):
        m = telemetry_t.decode(data)
        rr.set_time("step", sequence=m.plant_step)
        rr.log("world/tcp_desired", rr.Points3D([m.O_p_EE_d_m]))
        h, q = stiffness_ellipsoid(m.K_trans_N_m)
        rr.log("world/stiffness", rr.Ellipsoids3D(centers=[m.O_p_EE_m], half_sizes=[h], quaternions=[q]))
        rr.log("series/tank_J", rr.Scalars(m.tank_energy_J))
        rr.log("series/position_error_m", rr.Scalars(float(np.linalg.norm(m.e_pos_m))))
        rr.log("series/fault_bits", rr.Scalars(float(m.fault_bits)))

    # a deep queue: the 1 kHz streams arrive faster than one message is drawn; LCM's default (30) drops them
    for sub in (lc.subscribe("VARIMP_GROUND_TRUTH", on_gt), lc.subscribe("VARIMP_TELEMETRY", on_tm)):
        sub.set_queue_capacity(100000)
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
    rr.disconnect()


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
    counts = record(a.log, a.save, scene, a.urdf, spawn=not a.save)
    if not any(counts.values()):
        print(f"varimp-view: no varimp telemetry or ground truth in {' '.join(a.log)}", file=sys.stderr)
        return 1
    print(f"varimp-view: {counts['telemetry']} telemetry and {counts['ground_truth']} ground-truth steps"
          + (f" in {a.save}" if a.save else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
