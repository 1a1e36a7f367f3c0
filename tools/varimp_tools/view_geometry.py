"""The robot as varimp-view draws it: the Panda's URDF visual geometry (links, origins, meshes as boxes and
cylinders), rotations as rerun's quaternions, and the scales that turn a stiffness and a force into lengths.
Split from view.py (the recording and the live viewer), which uses these."""

import math
import xml.etree.ElementTree as ET

import numpy as np

from varimp_tools import locations

STIFFNESS_M_PER_N_M = 0.01 / 200.0
FORCE_M_PER_N = 0.01 / 2.0


def default_urdf():
    return locations.data("models") / "panda.urdf"


def rpy_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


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
        self.joints = [
            (j.get("type"), j.find("parent").get("link"), j.find("child").get("link"), origin(j))
            for j in root.findall("joint")
        ]
        self.base = root.findall("link")[0].get("name")

    def poses(self, q):
        """{link: 4x4 pose in O} for joint angles q (the revolute joints in file order); q of shape (N, n)
        gives (N, 4, 4) poses, one per row."""
        q = np.asarray(q, float)
        lead = q.shape[:-1]
        T = {self.base: np.broadcast_to(np.eye(4), lead + (4, 4))}
        k = 0
        for typ, parent, child, T_pj in self.joints:
            Tj = T[parent] @ T_pj
            if typ == "revolute":
                c, s = np.cos(q[..., k]), np.sin(q[..., k])
                Rz = np.zeros(lead + (4, 4))
                Rz[..., 0, 0], Rz[..., 0, 1], Rz[..., 1, 0], Rz[..., 1, 1] = c, -s, s, c
                Rz[..., 2, 2] = Rz[..., 3, 3] = 1.0
                Tj = Tj @ Rz
                k += 1
            T[child] = Tj
        return T


def quat_xyzw(R):
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat()


def log_robot_geometry(rec, urdf):
    """Each link's visuals, once (static), in the link's own entity frame."""
    import rerun as rr

    for link, vis in urdf.visuals.items():
        for i, (T, kind, d) in enumerate(vis):
            path = f"world/robot/{link}/visual{i}"
            rec.log(path, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
            if kind == "cylinder":
                rec.log(
                    path + "/shape",
                    rr.Cylinders3D(lengths=[d["length"]], radii=[d["radius"]], colors=[(200, 200, 210)]),
                    static=True,
                )
            elif kind == "sphere":
                rec.log(
                    path + "/shape",
                    rr.Ellipsoids3D(half_sizes=[[d["radius"]] * 3], colors=[(200, 200, 210)], fill_mode="solid"),
                    static=True,
                )
            elif kind == "box":
                rec.log(
                    path + "/shape",
                    rr.Boxes3D(sizes=[d["size"]], colors=[(120, 120, 130)], fill_mode="solid"),
                    static=True,
                )


def stiffness_ellipsoid(K3):
    """Half-sizes [m] and rotation (xyzw) of K's ellipsoid: eigenvalues times STIFFNESS_M_PER_N_M. K3: one
    row-major 3x3 (9 values) or N of them (N, 9), giving (3,), (4,) or (N, 3), (N, 4)."""
    K = np.asarray(K3, float).reshape(-1, 3, 3)
    w, V = np.linalg.eigh(0.5 * (K + np.swapaxes(K, 1, 2)))
    V[np.linalg.det(V) < 0, :, 0] *= -1.0  # a rotation, not a reflection
    half, quat = np.clip(w, 0.0, None) * STIFFNESS_M_PER_N_M, quat_xyzw(V)
    return (half[0], quat[0]) if np.ndim(K3) == 1 else (half, quat)
