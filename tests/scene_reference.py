"""Independent numpy references of the plant's scene laws, written from the papers and the documented
models (sim_plant/scene/scene.hpp), shared by the law tests (tests/py) and the bus tests (tests/bus)."""

import numpy as np


def paper2_field(kind, level, x, v):
    """Paper 2's fields in its own words: Section V-A/B (level 0) and V-C (levels 1..5)."""
    if kind == "linear":
        k, b = (20.0, 4.0) if level == 0 else (8 * (1 + 5 * level), 0.4 * (1 + 2 * level))
        return np.array([k * x[0] + b * v[0], k * x[1] + b * v[1], 0.0])
    if level == 0:
        return np.array(
            [
                28 * np.sin(160 * x[0]) ** 2 * x[0] + 4 * np.sin(80 * x[0]) ** 2 * v[0],
                28 * np.cos(240 * x[1]) ** 2 * x[1] + 4 * np.cos(40 * x[1]) ** 2 * v[1],
                0.0,
            ]
        )
    L = level
    return np.array(
        [
            20 * (1 + 3 * L) * np.sin(10 * x[0]) ** 2 * x[0] + 8 * (1 + L) * np.sin(10 * x[0]) ** 2 * v[0],
            20 * (1 + 3 * L) * np.cos(10 * x[1]) ** 2 * x[1] + 8 * (1 + L) * np.cos(10 * x[1]) ** 2 * v[1],
            0.0,
        ]
    )


def surface(c, curved, x, y):
    z, gx, gy = c["offset"], 0.0, 0.0
    if curved:
        R = c["R"]
        z -= R - np.sqrt(R * R - x * x)
        gx = -x / np.sqrt(R * R - x * x)
    a, lam = c["rough"], c["lam"]
    w = 2 * np.pi / lam
    z += a * np.sin(w * x) * np.sin(w * y)
    gx += a * w * np.cos(w * x) * np.sin(w * y)
    gy += a * w * np.sin(w * x) * np.cos(w * y)
    n = np.array([-gx, -gy, 1.0])
    return z, n / np.linalg.norm(n)


def contact(c, curved, x, v, t):
    z, n = surface(c, curved, x[0], x[1])
    depth = (z - x[2]) * n[2]
    if depth <= 0:
        return np.zeros(3), depth
    vn = v @ n
    Fn = max(0.0, c["k"] * depth - c["c"] * vn)
    vt = v - vn * n
    drag = c["drag"] + c["mu"] * Fn / np.sqrt(vt @ vt + c["eps"] ** 2)
    t1 = np.cross(n, [0.0, 1.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    ph = 2 * np.pi * c["f"] * t
    return Fn * n - drag * vt + c["A"] * (np.cos(ph) * t1 + np.sin(ph) * t2), depth


def path(shape, R, span, s):
    w = 2 * np.pi
    if shape == "circle":
        return np.array([R * np.cos(w * s), R * np.sin(w * s), 0.0])
    if shape == "eight":
        return np.array([R * np.sin(w * s), 0.5 * R * np.sin(2 * w * s), 0.0])
    th = -0.5 * span + span * 0.5 * (1 - np.cos(w * s))
    return np.array([R * np.cos(th), R * np.sin(th), 0.0])


def schedule(t, start, passes, pause):
    """(pass, phase s, moving) at time t: wait, then each pass followed by a pause."""
    tau = t - start
    if tau < 0:
        return -1, 0.0, False
    for i, T in enumerate(passes):
        if tau < T:
            return i, tau / T, True
        tau -= T
        if tau < pause:
            return i, 1.0, False
        tau -= pause
    return len(passes), 1.0, False
