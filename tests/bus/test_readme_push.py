"""The README's "Plant and controller on a bus" block, run as written (its bus URI swapped for this namespace's
udp_multicast one): a lock-step plant with the human from CAN keeps to the wall clock (--pace 1, its default
then), so varimp-push's 2 s push acts on the arm for 2 s of simulated time and moves it. The controller's
telemetry (LCM, as the README leaves it) shows the force it was pushed with, step by step, and where the hand
went. The plant ends with its scene; the controller, as a user would, is stopped then (SIGTERM: it exits 0)."""

import os
import re
import shlex
import subprocess

import lcm
import numpy as np
import pytest

from conftest import ROOT, URIS

LCM_URL = "udpm://239.255.76.67:7667?ttl=0"


def readme_block():
    """The block's three commands, each as argv, and whether it runs in the background."""
    section = (ROOT / "README.md").read_text().split("## Plant and controller on a bus", 1)[1]
    block = re.search(r"```\n(.*?)```", section, re.S).group(1)
    commands = []
    for line in block.splitlines():
        argv = shlex.split(line, comments=True)
        if argv:
            commands.append((argv[:-1], True) if argv[-1] == "&" else (argv, False))
    return commands


@pytest.mark.netns_only
def test_the_readme_push_block_moves_the_arm_for_the_push_s_two_seconds():
    from varimp import telemetry_t

    (plant_cmd, bg1), (ctrl_cmd, bg2), (push_cmd, bg3) = readme_block()
    assert bg1 and bg2 and not bg3 and "--lockstep" in plant_cmd and push_cmd[0].endswith("varimp-push")
    assert push_cmd[-2:] == ["--duration-s", "2"]
    swap = lambda argv: [URIS["udpmc"] if a == "socketcan:vcan0" else a for a in argv]  # noqa: E731
    lc = lcm.LCM(LCM_URL)
    rows = []
    lc.subscribe("VARIMP_TELEMETRY", lambda ch, data: rows.append(telemetry_t.decode(data)))
    env = {**os.environ, "LCM_DEFAULT_URL": LCM_URL}
    opts = dict(cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    plant = subprocess.Popen(swap(plant_cmd), **opts)
    ctrl = subprocess.Popen(swap(ctrl_cmd), **opts)
    push = subprocess.Popen(swap(push_cmd), **opts)
    try:
        while plant.poll() is None:
            lc.handle_timeout(50)
            assert len(rows) < 20000, "the plant ran past its scene"
        while lc.handle_timeout(300) > 0:
            pass
        ctrl.terminate()
        assert ctrl.wait(timeout=30) == 0, ctrl.stderr.read()
        assert push.wait(timeout=30) == 0, push.stderr.read()
        assert plant.returncode == 0, plant.stderr.read()
    finally:
        for p in (plant, ctrl, push):
            if p.poll() is None:
                p.kill()
                p.wait()
    assert len(rows) >= 9000, len(rows)  # the scene's 10 s, every step's telemetry (udpm on loopback)
    step = np.array([r.plant_step for r in rows])
    f_y = np.array([r.O_F_human_N[1] for r in rows])
    pushed_s = len(np.unique(step[f_y > 5.0])) * 1e-3  # simulated time the controller felt the push [s]
    y = np.array([r.O_p_EE_m[1] for r in rows])
    print(f"pushed for {pushed_s:.3f} s of simulated time, the hand moved {100 * (y.max() - y[0]):.1f} cm along +y")
    assert abs(pushed_s - 2.0) <= 0.2, pushed_s
    assert y.max() - y[0] > 0.30, (y[0], y.max())  # the hand followed the push along +y (the README's bound)
