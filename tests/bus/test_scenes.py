"""The plant's scenes on the bus (lock-step with the trivial joint-damping varimp_ctrl, ground truth in an
LCM log; real time: over LCM udpm): the plant's ground truth holds every step and its TCP pose equals the
firmware's kinematics, the door handle stays on the hinge arc, the virtual field and the carving contact act
as documented at every step (numpy references of tests/scene_reference.py on the ground-truth state), the
human operator model drags the arm along its path, a python-can script's FtWrench frames and LCM
human_force_t messages push the arm and expire, and the real-time clock keeps 1 kHz."""

import math
import subprocess
import time

import can
import numpy as np
import pytest
from scene_reference import contact, paper2_field

from conftest import BIN, ROOT, assert_every_step, python_bus, run_plant_collect, write_scene
from varimp_tools import protocol

DB = protocol.load_dbc()
SCENES = ROOT / "sim_plant" / "scenes"


def task_state(m):
    """TCP position in task coordinates and TCP velocity, from one ground-truth message."""
    return np.array(m.O_p_TCP_m) - np.array(m.O_p_task_origin_m), np.array(m.O_v_TCP[:3])


@pytest.mark.netns_only
def test_field_scene_applies_paper2_field_every_step():
    got = run_plant_collect(["--scene", str(SCENES / "field_linear.toml"), "--duration-s", "3"], [])
    assert_every_step([m.step for m in got], 3000)
    x0, _ = task_state(got[0])
    assert x0 == pytest.approx([0.10, 0.0, 0.0], abs=1e-12)  # the circle starts at the start TCP
    worst = 0.0
    for m in got:
        x, v = task_state(m)
        d = paper2_field("linear", 0, x, v)
        worst = max(worst, float(np.max(np.abs(np.array(m.O_W_disturbance[:3]) - d))))
        assert list(m.O_W_disturbance[3:]) == [0.0, 0.0, 0.0]
    print(f"field in ground truth against d = 20 x + 4 x' at the TCP: worst {worst:.1e} N")
    assert worst < 1e-9
    # the operator drags the arm along the circle (paper 2, eq. 2), against joint damping and the field
    err = [np.linalg.norm(np.array(m.O_p_TCP_m) - np.array(m.O_p_human_target_m)) for m in got]
    moved = max(np.linalg.norm(np.array(m.O_p_TCP_m) - np.array(got[0].O_p_TCP_m)) for m in got)
    print(
        f"human model: TCP to target RMS {1e3 * np.sqrt(np.mean(np.square(err))):.1f} mm, max {1e3 * max(err):.1f} mm; "
        f"TCP moved up to {1e2 * moved:.1f} cm"
    )
    assert moved > 0.08 and max(err) < 0.05
    assert {m.human_pass for m in got} == {-1, 0}


@pytest.mark.netns_only
def test_carving_contact_acts_as_documented_every_step():
    scene = SCENES / "carving.toml"
    got = run_plant_collect(["--scene", str(scene), "--duration-s", "3"], [])
    assert_every_step([m.step for m in got], 3000)
    c = dict(k=2e4, c=50.0, drag=20.0, mu=0.3, eps=1e-3, offset=0.0, R=0.3, rough=0.0, lam=0.01, A=1.0, f=40.0)
    worst, touching = 0.0, 0
    for m in got:
        x, v = task_state(m)
        F, depth = contact(c, False, x, v, m.sim_time_s)
        worst = max(worst, float(np.max(np.abs(np.array(m.O_W_contact[:3]) - F))))
        touching += depth > 0
    print(
        f"carving contact in ground truth against the model: worst {worst:.1e} N; in contact {touching} of {len(got)} "
        f"steps"
    )
    assert worst < 1e-8
    assert touching > len(got) // 2  # the human presses the tool into the board
    assert max(m.O_W_contact[2] for m in got) > 0.3  # the board pushes back


@pytest.mark.netns_only
def test_plant_ground_truth_every_step():
    """The plant publishes its ground truth each step of a lock-step run; the TCP pose it derives from the
    URDF equals the firmware's DH kinematics, and its TCP twist matches the motion between steps."""
    got = run_plant_collect(["--duration-s", "1"], ["--offset", "1:4", "--offset", "4:-3"])
    assert_every_step([m.step for m in got], 1000)
    q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
    assert list(got[0].q_rad) == pytest.approx(q0, abs=1e-12)
    fk = subprocess.run(
        [str(BIN / "varimp_math"), "fk", "--tcp"],
        input=" ".join(map(repr, q0)) + "\n",
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert list(got[0].O_p_TCP_m) == pytest.approx([float(v) for v in fk[:3]], abs=1e-9)
    for m in got:
        assert sum(c * c for c in m.O_quat_TCP) == pytest.approx(1.0, abs=1e-12)
        assert m.sim_time_s == pytest.approx(1e-3 * m.step, abs=1e-12)
    # the twist against the finite difference of the TCP positions (the arm moves under the damping law)
    assert max(abs(v) for m in got for v in m.O_v_TCP[:3]) > 0.05  # it moves: joints 1 and 4 are pushed
    # ODE steps semi-implicitly: the displacement over a step follows the velocity at its end, up to the
    # curvature of the path within one step (a frame or sign error would show as ~0.05 m/s)
    worst = 0.0
    for a, b in zip(got[100:900], got[101:901]):
        v_fd = [(pb - pa) / 1e-3 for pa, pb in zip(a.O_p_TCP_m, b.O_p_TCP_m)]
        worst = max(worst, max(abs(f - v) for f, v in zip(v_fd, b.O_v_TCP[:3])))
    print(f"TCP twist against the finite difference of TCP positions: worst {worst:.1e} m/s")
    assert worst < 1e-3


@pytest.mark.netns_only
def test_door_handle_follows_the_hinge_arc():
    """The door scene with the rigid grasp (a ball joint): the TCP grasps the handle; pushed by the controller, the
    handle stays on the hinge arc within 1 mm, and the door angle in ground truth matches the handle pose."""
    radius = 0.3
    scene = write_scene(f'[scene]\nkind = "door"\n[door]\nradius_m = {radius}\ngrasp = "rigid"\n')
    got = run_plant_collect(["--duration-s", "4", "--scene", scene], ["--offset", "2:-4", "--offset", "4:4"])
    assert_every_step([m.step for m in got], 4000)
    hinge = (got[0].O_p_TCP_m[0], got[0].O_p_TCP_m[1] + radius)  # closed: the panel runs along -y
    radius_err = angle_err = 0.0
    for m in got:
        dx, dy = m.O_p_TCP_m[0] - hinge[0], m.O_p_TCP_m[1] - hinge[1]
        radius_err = max(radius_err, abs(math.hypot(dx, dy) - radius))
        angle_err = max(angle_err, abs(math.atan2(-dx, -dy) - m.door_angle_rad))
    print(
        f"door: opened to {got[-1].door_angle_rad:.3f} rad; handle off the arc by at most {1e3 * radius_err:.4f} mm; "
        f"angle against the handle pose {angle_err:.1e} rad"
    )
    assert got[-1].door_angle_rad > 0.2  # it opened
    assert radius_err < 1e-3 and angle_err < 1e-3


def test_the_compliant_grasp_is_its_spring_damper():
    """The door scene's default grasp (paper 1's soft hand): the handle's force on the hand is the grasp's
    spring-damper, F = -k d - c d', d = TCP - handle, the handle at the door's angle on its arc about the hinge
    (ground truth), within 2 % of the largest force (ODE integrates the spring implicitly: its force is the
    step's end state's); the hand then sits off the arc by the spring's deflection, F / k."""
    radius, k, c = 0.3, 800.0, 25.0
    scene = write_scene(
        f'[scene]\nkind = "door"\n[door]\nradius_m = {radius}\ngrasp_stiffness_N_m = {k}\ngrasp_damping_Ns_m = {c}\n'
    )
    got = run_plant_collect(["--duration-s", "4", "--scene", scene], ["--offset", "2:-4", "--offset", "4:4"])
    assert_every_step([m.step for m in got], 4000)
    p0 = np.array(got[0].O_p_TCP_m)
    hinge = p0[:2] + np.array([0.0, radius])
    th = np.array([m.door_angle_rad for m in got])
    handle = np.c_[hinge[0] - radius * np.sin(th), hinge[1] - radius * np.cos(th), np.full(len(th), p0[2])]
    d = np.array([m.O_p_TCP_m for m in got]) - handle
    F = np.array([m.O_W_contact[:3] for m in got])
    model = -k * d - c * np.gradient(d, 1e-3, axis=0)
    err = np.abs(F - model)[10:].max()
    print(
        f"compliant grasp: largest |F| {np.abs(F).max():.2f} N, largest |d| {1e3 * np.abs(d).max():.2f} mm, "
        f"largest |F - (-k d - c d')| {err:.3f} N; door opened to {th[-1]:.3f} rad"
    )
    assert th[-1] > 0.2 and np.abs(F).max() > 1.0
    assert err < 0.02 * np.abs(F).max()


def ft_frame(fx, fy, fz, counter, source=1):
    data = protocol.encode(DB, "FtWrench", {"Source": source, "Fx": fx, "Fy": fy, "Fz": fz}, counter)
    return can.Message(
        arbitration_id=DB.get_message_by_name("FtWrench").frame_id,
        data=data,
        is_fd=True,
        bitrate_switch=True,
        is_extended_id=False,
    )


def test_can_ftwrench_frames_push_the_arm(backend):
    """Lock-step: a python-can script sends 20 FtWrench frames of 10 N along +y, one per 5 ms of wall time,
    once the plant runs: the plant applies exactly that wrench at the TCP and the arm moves along +y."""
    state = {"counter": 0, "last": 0.0}
    with python_bus(backend) as bus:

        def during(lc, running):
            now = time.monotonic()
            if running and state["counter"] < 20 and now - state["last"] >= 0.005:  # once the plant runs
                bus.send(ft_frame(0.0, 10.0, 0.0, state["counter"] % 256))
                state["counter"] += 1
                state["last"] = now

        summary = {}
        got = run_plant_collect(
            ["--scene", str(SCENES / "push_can.toml"), "--duration-s", "6"],
            [],
            backend=backend,
            during=during,
            summary=summary,
        )
    pushed = [m for m in got if m.O_W_human[1] != 0.0]
    dy = max(m.O_p_TCP_m[1] for m in got) - got[0].O_p_TCP_m[1]
    print(
        f"CAN push ({backend}, lock-step): {summary['human_msgs']} of {state['counter']} frames applied, "
        f"{len(pushed)} steps pushed, TCP +{1e3 * dy:.1f} mm along y"
    )
    assert summary["human_msgs"] == 20 and pushed
    assert all(m.O_W_human[:6] == pytest.approx((0.0, 10.0, 0.0, 0.0, 0.0, 0.0), abs=1e-3) for m in pushed)
    assert dy > 0.005
    # its end in time (the dead-man) is wall-clock: tested in real time below


@pytest.mark.netns_only
@pytest.mark.realtime
def test_can_push_dead_man_in_real_time():
    """Real time: frames every 5 ms for 1.5 s of wall time; the push lasts as long, and ends within the
    scene's 100 ms dead-man time of the last frame."""
    state = {"counter": 0, "t0": None, "last": 0.0}
    with python_bus("udpmc") as bus:

        def during(lc, running):
            now = time.monotonic()
            state["t0"] = state["t0"] or (now if running else None)
            if running and now - state["t0"] < 1.5 and now - state["last"] >= 0.005:
                bus.send(ft_frame(0.0, 10.0, 0.0, state["counter"] % 256))
                state["counter"] += 1
                state["last"] = now

        summary = {}
        # a lenient watchdog: this test is about the dead-man, not about the scheduler of a shared VM (with 50 ms
        # a CI run braked at step 132: a real-time plant that stalls steps the missed ticks back to back, unanswered)
        got = run_plant_collect(
            ["--scene", str(SCENES / "push_can.toml"), "--duration-s", "3", "--watchdog-ms", "500"],
            [],
            10000,
            lockstep=False,
            during=during,
            summary=summary,
        )
    assert summary["human_msgs"] > 100 and summary["brake_step"] == -1
    pushed = [m for m in got if m.O_W_human[1] != 0.0]
    first, last = min(m.sim_time_s for m in pushed), max(m.sim_time_s for m in pushed)
    dy = max(m.O_p_TCP_m[1] for m in got) - got[0].O_p_TCP_m[1]
    print(
        f"CAN push (real time): {summary['human_msgs']} frames applied, pushed from {first:.2f} s to {last:.2f} s, "
        f"TCP +{1e2 * dy:.1f} cm along y"
    )
    assert dy > 0.05
    assert 1.3 < last - first < 1.5 + 0.1 + 0.05
    assert all(m.O_W_human[1] == 0.0 for m in got if m.sim_time_s > last)


@pytest.mark.netns_only
@pytest.mark.realtime
def test_lcm_human_force_pushes_and_reaches_the_controller_as_ftwrench():
    from varimp import human_force_t

    state = {"seq": 0, "t0": None, "last": 0.0}
    frames = []
    with python_bus("udpmc") as bus:

        def during(lc, running):
            now = time.monotonic()
            state["t0"] = state["t0"] or now
            if now - state["t0"] < 1.0 and now - state["last"] >= 0.01:
                msg = human_force_t()
                msg.utime_us, msg.seq, msg.source = int(now * 1e6), state["seq"], 2
                msg.O_F_N, msg.O_T_Nm, msg.valid_for_ms = [-8.0, 0.0, 0.0], [0.0, 0.0, 0.0], 50
                lc.publish("VARIMP_HUMAN_FORCE", msg.encode())
                state["seq"] += 1
                state["last"] = now
            while (f := bus.recv(timeout=0)) is not None:
                if f.arbitration_id == DB.get_message_by_name("FtWrench").frame_id:
                    frames.append(DB.decode_message(f.arbitration_id, bytes(f.data), decode_choices=False))

        summary = {}
        got = run_plant_collect(
            ["--scene", str(SCENES / "push_lcm.toml"), "--duration-s", "2.5", "--watchdog-ms", "500"],
            [],
            10000,
            lockstep=False,
            during=during,
            summary=summary,
        )
    pushed = [m for m in got if m.O_W_human[0] != 0.0]
    assert summary["human_msgs"] > 50 and pushed
    assert all(m.O_W_human[:3] == pytest.approx((-8.0, 0.0, 0.0), abs=1e-12) for m in pushed)
    assert got[-1].O_W_human[0] == 0.0  # expired after valid_for_ms
    dx = got[0].O_p_TCP_m[0] - min(m.O_p_TCP_m[0] for m in got)
    ft_pushed = [f for f in frames if f["Fx"] != 0.0]
    print(
        f"LCM push: {summary['human_msgs']} messages applied, {len(pushed)} steps pushed, TCP {1e2 * dx:.1f} cm along "
        f"-x; "
        f"{len(ft_pushed)} of {len(frames)} FtWrench frames carry it"
    )
    assert dx > 0.01
    assert ft_pushed and all(f["Source"] == 2 and f["Fx"] == pytest.approx(-8.0, abs=1e-3) for f in ft_pushed)


@pytest.mark.netns_only
@pytest.mark.realtime
def test_real_time_clock_keeps_1khz():
    summary = {}
    # the 1 kHz clock, not the controller's scheduling on a shared VM: a 500 ms watchdog (with 50 ms a CI run once
    # braked at step 641 after a controller stall, then answered the queued states: 1994 of 2000 applied)
    got = run_plant_collect(["--duration-s", "2", "--watchdog-ms", "500"], [], 5000, lockstep=False, summary=summary)
    print(f"real time: 2000 steps in {summary['wall_s']:.3f} s wall, {summary['commands']} commands applied")
    assert summary["steps"] == 2000
    assert 1.98 < summary["wall_s"] < 2.2
    assert summary["commands"] > 1900 and summary["brake_step"] == -1
    assert len(got) > 1900
    # ground truth utime_us is the real clock in real time (simulated time in lock-step): 1 ms per step
    period_us = (got[-1].utime_us - got[0].utime_us) / (got[-1].step - got[0].step)
    print(f"real time: ground truth utime_us advances {period_us:.1f} us per step")
    assert 990 < period_us < 1020 and got[0].utime_us > 1e6 * 1.0


@pytest.mark.netns_only
def test_door_intervention_resists_the_opening(tmp_path):
    """The door scene's intervention (paper 1, Fig. 5c): a torque against the opening during a window of
    the run; pushed by the same joint torques, the door opens less, and only from the window on."""
    runs = {}
    for name, torque in (("free", 0.0), ("held", 1.0)):
        scene = tmp_path / f"{name}.toml"
        scene.write_text(
            f'[scene]\nkind = "door"\n[door.intervention]\ntorque_Nm = {torque}\nstart_s = 1.0\nend_s = 3.0\n'
        )
        runs[name] = run_plant_collect(
            ["--scene", str(scene), "--duration-s", "3"], ["--offset", "2:-4", "--offset", "4:4"]
        )
    angle = {name: {m.step: m.door_angle_rad for m in got} for name, got in runs.items()}
    common = sorted(set(angle["free"]) & set(angle["held"]))
    before = [k for k in common if k <= 1000]
    print(
        f"door angle at 3 s: free {angle['free'][common[-1]]:.3f} rad, held from 1 s on "
        f"{angle['held'][common[-1]]:.3f} rad"
    )
    assert all(angle["free"][k] == angle["held"][k] for k in before)  # identical until the window opens
    assert angle["held"][common[-1]] < angle["free"][common[-1]] - 0.05
    assert min(min(a.values()) for a in angle.values()) > -0.015  # the frame (its stop at -0.01 rad)


@pytest.mark.netns_only
def test_joint_friction_acts_in_the_plant(tmp_path):
    """Viscous joint friction from the scene: the ground truth's friction torque is -b dq at every step
    received, and the same joint torques move the arm less than without friction."""
    b = [2.0, 2.0, 2.0, 2.0, 1.0, 1.0, 1.0]
    scene = tmp_path / "viscous.toml"
    scene.write_text(f'[friction]\nmodel = "viscous"\nviscous_Nms_rad = {b}\n')
    args = ["--offset", "1:3", "--offset", "4:-3"]
    with_f = run_plant_collect(["--scene", str(scene), "--duration-s", "1"], args)
    without = run_plant_collect(["--duration-s", "1"], args)
    worst = max(abs(t + bi * dq) for m in with_f for t, bi, dq in zip(m.tau_friction_Nm, b, m.dq_rad_s))
    assert worst < 1e-12
    assert all(t == 0.0 for m in without for t in m.tau_friction_Nm)
    travel = {name: abs(got[-1].q_rad[0] - got[0].q_rad[0]) for name, got in (("with", with_f), ("without", without))}
    print(
        f"joint 1 travel in 1 s: {travel['without']:.3f} rad without friction, {travel['with']:.3f} rad with b = 2 "
        f"Nms/rad"
    )
    assert travel["with"] < 0.8 * travel["without"]


@pytest.mark.netns_only
@pytest.mark.realtime
def test_human_wrench_bounds_on_lcm_and_can():
    """The plant applies a human wrench from outside only within the scene's bounds (human.max_force_N = 100 N by
    default, max_rate_hz = 1100): over LCM, 150 N, NaN and -Inf messages are refused and a burst of 2500 messages per
    second
    is cut at the rate; over CAN (source can), a 150 N FtWrench frame is refused. Refused means never applied
    (ground truth human wrench zero) and counted (summary human_rejected)."""
    from varimp import human_force_t

    def lcm_msg(fx, seq):
        m = human_force_t()
        m.utime_us, m.seq, m.source = int(time.monotonic() * 1e6), seq, 2
        m.O_F_N, m.O_T_Nm, m.valid_for_ms = [fx, 0.0, 0.0], [0.0, 0.0, 0.0], 50
        return m.encode()

    state = {"sent": 0, "t0": None}

    def during(lc, running):
        if not running:
            return
        if state["sent"] < 50:  # beyond the force bound, or not a number at all
            lc.publish(
                "VARIMP_HUMAN_FORCE", lcm_msg((-150.0, float("nan"), -float("inf"))[state["sent"] % 3], state["sent"])
            )
            state["sent"] += 1
            return
        now = time.monotonic()
        state["t0"] = state["t0"] or now
        while now - state["t0"] < 1.0 and state["sent"] - 50 < 2500 * (now - state["t0"]):  # 2500 per second
            lc.publish("VARIMP_HUMAN_FORCE", lcm_msg(-5.0, state["sent"]))
            state["sent"] += 1

    summary = {}
    got = run_plant_collect(
        ["--scene", str(SCENES / "push_lcm.toml"), "--duration-s", "1.5", "--watchdog-ms", "500"],
        [],
        10000,
        lockstep=False,
        during=during,
        summary=summary,
    )
    forces = [m.O_W_human[0] for m in got]
    print(f"LCM bounds: {summary['human_msgs']} applied, {summary['human_rejected']} refused of {state['sent']}")
    assert state["sent"] > 2000 and min(forces) >= -5.0 - 1e-9  # -150 N never applied
    assert all(math.isfinite(f) for m in got for f in m.O_W_human)  # nor NaN or -Inf
    assert any(abs(f + 5.0) < 1e-9 for f in forces)
    # the rate bound: at most 1100 of them in a second (a window may straddle the burst: 2 x 1100 at most)
    assert summary["human_rejected"] >= 50 + 100 and summary["human_msgs"] <= 2200
    state2 = {"counter": 0, "last": 0.0}
    with python_bus("udpmc") as bus:

        def during_can(lc, running):
            now = time.monotonic()
            if running and state2["counter"] < 40 and now - state2["last"] >= 0.005:
                fy = 150.0 if state2["counter"] < 20 else 10.0
                bus.send(ft_frame(0.0, fy, 0.0, state2["counter"] % 256))
                state2["counter"] += 1
                state2["last"] = now

        summary2 = {}
        got = run_plant_collect(
            ["--scene", str(SCENES / "push_can.toml"), "--duration-s", "6"], [], during=during_can, summary=summary2
        )
    assert max(m.O_W_human[1] for m in got) == pytest.approx(10.0, abs=1e-3)  # 150 N never applied
    assert summary2["human_rejected"] == 20 and summary2["human_msgs"] == state2["counter"] - 20 > 0
    print(f"CAN bounds: {summary2['human_rejected']} frames of 150 N refused, {summary2['human_msgs']} of 10 N applied")
