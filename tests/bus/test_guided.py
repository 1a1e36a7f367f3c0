"""Guided mode (paper 2's admittance reference, law = off) in closed loop: the python-can push tool's
constant 10 N along +y moves the TCP along +y, seen in the controller's LCM telemetry; hold mode keeps
the TCP in place under the same push."""
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import BIN, GROUP, LCM_URL, PORT, ROOT, run_plant_collect, write_scene

PUSH_ARGS = {"socketcan": ["--interface", "socketcan", "--channel", "vcan0"],
             "udpmc": ["--interface", "udp_multicast", "--channel", GROUP, "--port", str(PORT)]}


def push_run(backend, mode, tool_args=("constant", "--force", "0", "10", "0", "--duration-s", "60")):
    """Lock-step run while the push tool sends (by default 10 N along +y; it starts first and outlasts the run)."""
    cfg = write_scene(f"[controller]\nmode = \"{mode}\"\n")
    push = subprocess.Popen([sys.executable, "-m", "varimp_tools.push", *PUSH_ARGS[backend], *tool_args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONPATH": str(ROOT / "tools")})
    try:
        time.sleep(1.5)  # python-can up and sending
        assert push.poll() is None, push.stderr.read()
        tm, summary = [], {}
        run_plant_collect(["--scene", str(ROOT / "sim_plant" / "scenes" / "push_can.toml"), "--duration-s", "4"],
                          ["--config", cfg], 20000, backend=backend, telemetry=tm, summary=summary)
    finally:
        push.terminate()
        push.wait(timeout=10)
    assert summary["human_msgs"] > 0 and summary["brake_step"] == -1, summary
    return tm


def test_constant_push_moves_the_tcp_in_guided_mode(backend):
    tm = push_run(backend, "guided")
    pushed = [m for m in tm if m.O_F_human_N[1] != 0.0]
    assert pushed, "the controller never saw the push"
    t0 = pushed[0].plant_step
    y0 = pushed[0].O_p_EE_m[1]
    within = [m.O_p_EE_m[1] - y0 for m in tm if t0 <= m.plant_step <= t0 + 2000]
    print(f"guided ({backend}): 10 N along +y moved the TCP {1e2 * max(within):.1f} cm along +y within 2 s "
          f"({len(tm)} telemetry messages, {len(pushed)} with the push)")
    assert max(within) >= 0.02
    assert all(m.mode == 2 for m in tm)


@pytest.mark.netns_only
def test_hold_mode_resists_the_push():
    tm = push_run("udpmc", "hold")
    y = [m.O_p_EE_m[1] for m in tm]
    print(f"hold: the same push moves the TCP {1e3 * (max(y) - y[0]):.1f} mm (10 N against 2000 N/m)")
    assert max(y) - y[0] < 0.008


@pytest.mark.netns_only
def test_csv_profile_pushes_along_its_force(tmp_path):
    profile = tmp_path / "push.csv"
    profile.write_text("t_s,fx_N,fy_N,fz_N\n0,-8,0,0\n60,-8,0,0\n")
    tm = push_run("udpmc", "guided", ("csv", str(profile)))
    pushed = [m for m in tm if m.O_F_human_N[0] != 0.0]
    assert pushed and all(m.O_F_human_N[0] == pytest.approx(-8.0, abs=1e-3) for m in pushed)
    dx = pushed[0].O_p_EE_m[0] - min(m.O_p_EE_m[0] for m in tm)
    print(f"csv profile: -8 N along x moved the TCP {1e2 * dx:.1f} cm along -x")
    assert dx > 0.02
