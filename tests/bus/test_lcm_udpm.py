"""A C publisher and a Python subscriber exchange the telemetry type over LCM udpm with ttl=0."""
import subprocess

import lcm
import pytest

from conftest import BIN, LCM_URL as URL, TESTBIN, assert_every_step, run_plant_collect, write_scene
from varimp import telemetry_t

COUNT = 300


def test_c_publisher_python_subscriber():
    lc = lcm.LCM(URL)
    got = []
    sub = lc.subscribe("VARIMP_TELEMETRY", lambda channel, data: got.append(telemetry_t.decode(data)))
    sub.set_queue_capacity(COUNT)
    pub = subprocess.Popen([str(TESTBIN / "lcm_telemetry_pub"), URL, str(COUNT), "1000"], stderr=subprocess.PIPE,
                           text=True)
    try:
        idle = 0
        while idle < 10 and len(got) < COUNT:  # until 1 s without a message after the publisher ended
            if lc.handle_timeout(100) <= 0 and pub.poll() is not None:
                idle += 1
        assert pub.wait(timeout=10) == 0, pub.stderr.read()
    finally:
        if pub.poll() is None:
            pub.kill()
        lc.unsubscribe(sub)
    assert [m.seq for m in got] == list(range(COUNT))
    for m in got:
        k = m.seq
        assert m.utime_us == 1000 * k and m.plant_step == k - 1 and m.fault_bits == 3 * k
        assert list(m.q_rad) == pytest.approx([0.001 * k + 0.1 * i for i in range(7)], abs=0)
        assert m.tank_energy_J == 0.5 + 0.001 * k
        assert m.step_time_us == pytest.approx(k * 0.25, abs=0)
        assert list(m.O_quat_EE) == [1.0, 0.0, 0.0, 0.0]


# The plant tests below need every ground-truth message of a 1 kHz lock-step run. Inside UML one CPU runs
# the plant, the controller and this Python subscriber, which then drops bursts of datagrams (5-7 % seen),
# so they run in the network-namespace suite only (make test-bus selects them with -m).
@pytest.mark.netns_only
def test_plant_ground_truth_every_step():
    """The plant publishes its ground truth each step of a lock-step run; the TCP pose it derives from the
    URDF equals the firmware's DH kinematics, and its TCP twist matches the motion between steps."""
    got = run_plant_collect(["--duration-s", "1"], ["--offset", "1:4", "--offset", "4:-3"], 5000)
    assert_every_step([m.step for m in got], 1000)
    q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
    assert list(got[0].q_rad) == pytest.approx(q0, abs=1e-12)
    fk = subprocess.run([str(BIN / "varimp_math"), "fk", "--tcp"], input=" ".join(map(repr, q0)) + "\n",
                        capture_output=True, text=True, check=True).stdout.split()
    assert list(got[0].O_p_TCP_m) == pytest.approx([float(v) for v in fk[:3]], abs=1e-9)
    for m in got:
        assert sum(c * c for c in m.O_quat_TCP) == pytest.approx(1.0, abs=1e-12)
        assert m.sim_time_s == pytest.approx(1e-3 * m.step, abs=1e-12)
    # the twist against the finite difference of the TCP positions (the arm moves under the damping law)
    assert max(abs(v) for m in got for v in m.O_v_TCP[:3]) > 0.05   # it moves: joints 1 and 4 are pushed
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
    """The door scene: the TCP grasps the handle; pushed by the controller, the handle stays on the hinge
    arc within 1 mm, and the door angle in ground truth matches the handle pose."""
    import math

    radius = 0.3
    scene = write_scene(f"[scene]\nkind = \"door\"\n[door]\nradius_m = {radius}\n")
    got = run_plant_collect(["--duration-s", "4", "--scene", scene], ["--offset", "2:-4", "--offset", "4:4"], 10000)
    assert_every_step([m.step for m in got], 4000)
    hinge = (got[0].O_p_TCP_m[0], got[0].O_p_TCP_m[1] + radius)   # closed: the panel runs along -y
    radius_err = angle_err = 0.0
    for m in got:
        dx, dy = m.O_p_TCP_m[0] - hinge[0], m.O_p_TCP_m[1] - hinge[1]
        radius_err = max(radius_err, abs(math.hypot(dx, dy) - radius))
        angle_err = max(angle_err, abs(math.atan2(-dx, -dy) - m.door_angle_rad))
    print(f"door: opened to {got[-1].door_angle_rad:.3f} rad; handle off the arc by at most {1e3 * radius_err:.4f} mm; "
          f"angle against the handle pose {angle_err:.1e} rad")
    assert got[-1].door_angle_rad > 0.2          # it opened
    assert radius_err < 1e-3 and angle_err < 1e-3
