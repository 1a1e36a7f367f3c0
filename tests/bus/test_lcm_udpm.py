"""A C publisher and a Python subscriber exchange the telemetry type over LCM udpm with ttl=0."""

import subprocess

import lcm
import pytest

from conftest import LCM_URL as URL
from conftest import TESTBIN
from varimp import telemetry_t

COUNT = 300


@pytest.mark.realtime  # 1 kHz on the wall clock into one socket's buffer
def test_c_publisher_python_subscriber():
    lc = lcm.LCM(URL)
    got = []
    sub = lc.subscribe("VARIMP_TELEMETRY", lambda channel, data: got.append(telemetry_t.decode(data)))
    sub.set_queue_capacity(COUNT)
    pub = subprocess.Popen(
        [str(TESTBIN / "lcm_telemetry_pub"), URL, str(COUNT), "1000"], stderr=subprocess.PIPE, text=True
    )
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
