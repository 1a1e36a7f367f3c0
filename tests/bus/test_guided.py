"""Guided mode (paper 2's admittance reference, law = off) in closed loop: the python-can push tool's
constant 10 N along +y moves the TCP along +y, seen in the controller's LCM telemetry; hold mode keeps
the TCP in place under the same push."""

import os
import select
import subprocess
import sys

import numpy as np
import pytest

from conftest import GROUP, PORT, ROOT, run_plant_collect, write_scene

PUSH_ARGS = {
    "socketcan": ["--interface", "socketcan", "--channel", "vcan0"],
    "udpmc": ["--interface", "udp_multicast", "--channel", GROUP, "--port", str(PORT)],
}


def push_run(backend, mode, tool_args=("constant", "--force", "0", "10", "0", "--duration-s", "60")):
    """Lock-step run while the push tool sends (by default 10 N along +y; it starts first and outlasts the run)."""
    cfg = write_scene(f'[controller]\nmode = "{mode}"\n')
    push = subprocess.Popen(
        [sys.executable, "-m", "varimp_tools.push", *PUSH_ARGS[backend], *tool_args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT / "tools")},
    )
    try:
        # its first frame sent, not a guessed start-up time: in UML importing python-can can outlast the run
        ready, _, _ = select.select([push.stdout], [], [], 60)
        line = push.stdout.readline() if ready else ""
        assert line.startswith("push: sending") and push.poll() is None, (
            line,
            push.stderr.read() if push.poll() is not None else "",
        )
        tm, summary = [], {}
        run_plant_collect(
            ["--scene", str(ROOT / "sim_plant" / "scenes" / "push_can.toml"), "--duration-s", "4"],
            ["--config", cfg],
            backend=backend,
            telemetry=tm,
            summary=summary,
        )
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
    print(
        f"guided ({backend}): 10 N along +y moved the TCP {1e2 * max(within):.1f} cm along +y within 2 s "
        f"({len(tm)} telemetry messages, {len(pushed)} with the push)"
    )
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
    # -4 N: -8 N for the whole run folds the arm toward its base until joint 2 is 0.2 rad beyond its limit
    # (the simulated arm has no end stops), where the controller refuses the states as ones no Panda can be in
    profile.write_text("t_s,fx_N,fy_N,fz_N\n0,-4,0,0\n60,-4,0,0\n")
    tm = push_run("udpmc", "guided", ("csv", str(profile)))
    pushed = [m for m in tm if m.O_F_human_N[0] != 0.0]
    assert pushed and all(m.O_F_human_N[0] == pytest.approx(-4.0, abs=1e-3) for m in pushed)
    dx = pushed[0].O_p_EE_m[0] - min(m.O_p_EE_m[0] for m in tm)
    print(
        f"csv profile: -4 N along x moved the TCP {1e2 * dx:.1f} cm along -x; joint 2 at "
        f"{min(m.q_rad[1] for m in tm):.3f} rad "
        f"(limit -1.7628)"
    )
    assert dx > 0.02


def learning_run(config, scene):
    """Paper 2's guided mode (firmware/app/configs/paper2/CONFIG.toml) in a scene whose operator model pushes;
    returns (telemetry, ground truth) paired by plant step."""
    tm = []
    gt = run_plant_collect(
        ["--scene", str(ROOT / "sim_plant" / "scenes" / scene)],
        ["--config", str(ROOT / "firmware" / "app" / "configs" / "paper2" / f"{config}.toml")],
        telemetry=tm,
    )
    by_step = {g.step: g for g in gt}
    return [(m, by_step[m.plant_step]) for m in tm if m.plant_step in by_step]


def tracking_rms(pairs, passes=None):
    e = [
        np.linalg.norm(np.subtract(g.O_p_TCP_m[:2], g.O_p_human_target_m[:2]))
        for _, g in pairs
        if g.human_pass >= 0 and (passes is None or g.human_pass in passes)
    ]
    return float(np.sqrt(np.mean(np.square(e))))


@pytest.mark.netns_only
def test_adaptive_law_learns_the_field_on_the_arm():
    """Paper 2, Section V-A on the simulated Panda: the 10 cm circle in d = 20 x + 4 x'; the adaptive law
    (eqs. 11-12) tracks the operator's target better than control off and its learned disturbance (in
    telemetry) approaches the field the plant applies (ground truth)."""
    off, ad = (
        learning_run("field_nonrep_off", "field_linear.toml"),
        learning_run("field_nonrep_adaptive", "field_linear.toml"),
    )
    second = [(m, g) for m, g in ad if g.sim_time_s > 5.0]
    d_hat = np.array([m.O_d_hat_N[:2] for m, _ in second])
    d = np.array([g.O_W_disturbance[:2] for _, g in second])
    rel = float(np.sqrt(np.sum((d_hat - d) ** 2) / np.sum(d**2)))
    print(
        f"arm, circle in d = 20 x + 4 x': tracking RMS off {1e3 * tracking_rms(off):.2f} mm, adaptive "
        f"{1e3 * tracking_rms(ad):.2f} mm; learned disturbance error over the second half {100 * rel:.0f} %"
    )
    assert tracking_rms(ad) < 0.5 * tracking_rms(off)
    assert rel < 0.75  # the rates are kept low enough for every simulated subject (higher: 37 %, but subjects diverge)
    assert all(m.law == 2 for m, _ in ad)


@pytest.mark.netns_only
def test_ilc_detects_four_iterations_and_tracks_better_than_off():
    """Paper 2, Section V-B on the simulated Panda: four passes of the 5 cm circle in the periodic field,
    with pauses between them; the controller counts four iterations and the iterative law tracks better
    than control off."""
    off, il = learning_run("field_rep_off", "field_periodic.toml"), learning_run("field_rep_ilc", "field_periodic.toml")
    print(
        f"arm, periodic field, 4 passes: tracking RMS off {1e3 * tracking_rms(off):.2f} mm, ILC "
        f"{1e3 * tracking_rms(il):.2f} mm; "
        f"ILC last pass {1e3 * tracking_rms(il, {3}):.2f} mm vs first {1e3 * tracking_rms(il, {0}):.2f} mm; "
        f"iterations counted {il[-1][0].iteration}"
    )
    assert il[-1][0].iteration == 4
    assert tracking_rms(il) < tracking_rms(off)
