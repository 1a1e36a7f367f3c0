"""The door experiment on any door of the envelope: at each of its 64 corners (radius 0.2 / 0.5 m, mass 1 / 8 kg,
hinge friction 0 / 0.5 Nm, closing spring 0 / 2 Nm/rad, hinge offset -3 / +3 cm along x and along y), Cases 1-3
with the hinge-estimating planner each complete the task: the door task ends done, the door within 5 deg of the
target at the end of the opening, and no fault, brake or refused state (the runner's validity check; it exits 1
otherwise). Shortened runs (4 s opening, 8 s each); the model is trained once per radius (netns: udp_multicast).
The grasp is rigid: the hinge estimate fits the hand's path, which a rigid grasp holds on the real door's arc (with
the soft hand's compliance the path lies between the plan and the arc, and the 0.2 m doors open 6-7 deg too far)."""

import itertools
import json
import os
import queue
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest
import tomli_w

from conftest import ROOT

ENV = {**os.environ, "PYTHONPATH": f"{ROOT / 'tools'}:{ROOT / 'build' / 'gen' / 'lcm' / 'python'}"}
CORNERS = list(itertools.product((0.2, 0.5), (1.0, 8.0), (0.0, 0.5), (0.0, 2.0), (-0.03, 0.03), (-0.03, 0.03)))


def door_run(out, scene, port, model=None):
    args = [
        sys.executable,
        "-m",
        "varimp_tools.door_experiment",
        "run",
        "--no-rrd",
        "--out",
        str(out),
        "--scene",
        str(scene),
        "--can",
        f"udpmc:239.74.163.2:{port}",
        "--runs",
        "case1,case2,case3",
        "--hinge",
        "estimate",
        "--open-s",
        "4",
        "--duration-s",
        "8",
    ] + (["--model", str(model)] if model else [])
    return subprocess.run(args, capture_output=True, text=True, env=ENV, timeout=600)


def scene_file(path, R, mass, friction, spring, dx, dy):
    path.write_text(
        tomli_w.dumps(
            {
                "scene": {"kind": "door", "duration_s": 8.0},
                "door": {
                    "radius_m": R,
                    "mass_kg": mass,
                    "friction_Nm": friction,
                    "spring_Nm_rad": spring,
                    "hinge_offset_m": [dx, dy],
                    "grasp": "rigid",
                },
            }
        )
    )
    return path


@pytest.mark.netns_only
def test_every_corner_of_the_door_envelope_opens_in_all_three_cases(tmp_path):
    models = {}
    for R in (0.2, 0.5):  # train once per radius (the nominal door the controller is told)
        first = next(c for c in CORNERS if c[0] == R)
        out = tmp_path / f"R{R}_train"
        p = door_run(out, scene_file(tmp_path / f"R{R}_train.toml", *first), 43113)
        assert p.returncode == 0, p.stderr
        models[R] = out / "teach" / "model.gmr"

    ports = queue.Queue()  # one bus per worker: a port is handed back only when its run has ended
    for port in (43114, 43115):
        ports.put(port)

    def corner(i_c):
        i, c = i_c
        out = tmp_path / f"corner{i}"
        port = ports.get()
        try:
            p = door_run(out, scene_file(tmp_path / f"corner{i}.toml", *c), port, models[c[0]])
        finally:
            ports.put(port)
        plan = json.loads((out / "plan.json").read_text()) if (out / "plan.json").exists() else {"runs": {}}
        return c, p, plan

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(corner, enumerate(CORNERS)))
    failed = []
    for c, p, plan in results:
        if p.returncode != 0:
            failed.append(
                f"R {c[0]} m, mass {c[1]} kg, friction {c[2]} Nm, spring {c[3]} Nm/rad, offset {c[4:]} m: "
                + p.stderr.strip()[-300:]
            )
        elif sorted(plan["runs"]) != ["case1", "case2", "case3"] or not all(r["valid"] for r in plan["runs"].values()):
            failed.append(f"corner {c}: runner exited 0 with {plan['runs']}")
    print(f"door envelope: {len(CORNERS) - len(failed)} of {len(CORNERS)} corners open in all three cases")
    assert not failed, "\n".join(failed)
