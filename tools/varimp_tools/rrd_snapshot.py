"""A still picture of a varimp-view recording (.rrd) at one step, drawn with matplotlib from the recording's
own data (read back with rerun's RRD reader): the Panda's link frames joined as a chain, the TCP's and the
target's whole paths, the stiffness ellipsoid and the door panel at that step. For the README and for
machines without a display, where the rerun viewer cannot run.

usage: python -m varimp_tools.rrd_snapshot REC.rrd OUT.png [--step K]   (default: the middle of the run)
"""

import argparse
import sys

import numpy as np

from varimp_tools import add_version, panda


def columns(path):
    """{entity: [(steps or None, {component: list of values})]} of every chunk in the recording."""
    from rerun.chunk import RrdReader

    out = {}
    for c in RrdReader(path).stream():
        rb = c.to_record_batch()
        steps = rb.column("step").to_numpy() if "step" in rb.schema.names else None
        comps = {n.split(":", 1)[1]: rb.column(n).to_pylist() for n in rb.schema.names if ":" in n}
        out.setdefault(c.entity_path, []).append((steps, comps))
    return out


def at_step(chunks, component, step):
    """The value of component at the last row at or before step (static rows: always)."""
    best, best_step = None, None
    for steps, comps in chunks:
        if component not in comps:
            continue
        if steps is None:
            return comps[component][0]
        i = np.searchsorted(steps, step, side="right") - 1
        if i >= 0 and (best_step is None or steps[i] > best_step):
            best, best_step = comps[component][i], steps[i]
    return best


def all_steps(data):
    s = [steps for chunks in data.values() for steps, _ in chunks if steps is not None]
    return np.unique(np.concatenate(s)) if s else np.array([0])


def draw(data, step, out_png):
    from scipy.spatial.transform import Rotation

    from varimp_tools import plots  # Agg first, and the one way figures are saved

    plt = plots.plt
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    chain = lambda e: (
        (1, 0) if e.endswith("hand") else (0, int("".join(ch for ch in e.rsplit("/", 1)[1] if ch.isdigit()) or 0))
    )
    links = sorted((e for e in data if e.startswith("/world/robot/") and e.count("/") == 3), key=chain)  # base to hand
    joints = [
        np.array(at_step(data[e], "translation", step)[0]) for e in links if at_step(data[e], "translation", step)
    ]
    if joints:
        J = np.array([[0.0, 0.0, 0.0]] + joints)
        ax.plot(
            J[:, 0],
            J[:, 1],
            J[:, 2],
            "-o",
            color="0.45",
            lw=6,
            ms=5,
            solid_capstyle="round",
            label="Panda (link frames)",
        )
    for entity, color, label in (
        ("/world/paths/tcp", "tab:blue", "TCP path"),
        ("/world/paths/tcp_desired", "tab:orange", "target path"),
    ):
        strips = at_step(data.get(entity, []), "strips", step)
        if strips:
            P = np.array(strips[0])
            ax.plot(P[:, 0], P[:, 1], P[:, 2], color=color, lw=1.2, label=label)
    ell = data.get("/world/stiffness", [])
    c, h, q = (at_step(ell, k, step) for k in ("centers", "half_sizes", "quaternions"))
    if c and h and q:
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
        S = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1) * np.array(h[0])
        P = S @ Rotation.from_quat(q[0]).as_matrix().T + np.array(c[0])
        ax.plot_wireframe(
            P[..., 0], P[..., 1], P[..., 2], color="tab:green", lw=0.5, label="stiffness K (1 cm per 200 N/m)"
        )
    door = data.get("/world/door", [])
    dc, dh, dq = (at_step(door, k, step) for k in ("centers", "half_sizes", "quaternions"))
    if dc and dh and dq:
        R = Rotation.from_quat(dq[0]).as_matrix()
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * np.array(dh[0])
        P = corners @ R.T + np.array(dc[0])
        for a, b in ((0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)):
            ax.plot(*zip(P[a], P[b]), color="saddlebrown", lw=1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"varimp recording at step {step} ({step * panda.CONTROL_PERIOD_S:.2f} s), robot base frame O")
    pts = [np.array(line.get_data_3d(), dtype=float).T for line in ax.lines]
    allp = np.concatenate(pts) if pts else np.zeros((1, 3))
    lo, hi = allp.min(0), allp.max(0)
    mid, half = (lo + hi) / 2, (hi - lo).max() / 2 + 0.02
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(max(0.0, mid[2] - half), max(0.0, mid[2] - half) + 2 * half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=22, azim=-130)
    ax.legend(loc="upper left", fontsize=8)
    plots.save(fig, out_png)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    ap.add_argument("rrd", metavar="REC.rrd")
    ap.add_argument("png", metavar="OUT.png")
    ap.add_argument("--step", type=int, help="the plant step to draw (default: the middle of the recording)")
    a = ap.parse_args(argv)
    try:
        data = columns(a.rrd)
    except (OSError, ValueError) as e:
        print(f"rrd_snapshot: {a.rrd}: {e}", file=sys.stderr)
        return 1
    steps = all_steps(data)
    step = a.step if a.step is not None else int(steps[len(steps) // 2])
    draw(data, step, a.png)
    print(f"rrd_snapshot: {a.png} at step {step}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
