"""varimp-view live: from LCM traffic (udpm in the test's network namespace) into a recording. Published
here: 50 ground-truth and 50 telemetry messages; the viewer, started with --lcm URL --save OUT.rrd, ends on
SIGINT (its documented Ctrl-C) and the recording holds one sample per message on the step timeline."""

import signal
import subprocess
import time

import lcm
import pytest
from rerun.chunk import RrdReader

from conftest import LCM_URL, ROOT
from varimp import ground_truth_t, telemetry_t

N = 50
pytestmark = pytest.mark.netns_only  # the fixed start-up wait is sized for the host, not for UML's slow imports


def test_live_lcm_into_a_recording(tmp_path):
    out = tmp_path / "live.rrd"
    viewer = subprocess.Popen(
        [str(ROOT / ".venv" / "bin" / "varimp-view"), "--lcm", LCM_URL, "--save", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # the viewer imports rerun, reads the URDF and subscribes, then says so: only then does the traffic start
        line = viewer.stderr.readline()
        assert line.startswith("varimp-view: listening on "), line + viewer.stderr.read()
        lc = lcm.LCM(LCM_URL)
        for k in range(N):
            gt = ground_truth_t()
            gt.step, gt.q_rad, gt.O_p_TCP_m = k, [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785], [0.5, 0.001 * k, 0.4]
            lc.publish("VARIMP_GROUND_TRUTH", gt.encode())
            tm = telemetry_t()
            tm.plant_step, tm.tank_energy_J = k, 1.0
            tm.K_trans_N_m = [400.0, 0, 0, 0, 400.0, 0, 0, 0, 400.0]
            lc.publish("VARIMP_TELEMETRY", tm.encode())
            time.sleep(0.005)
        time.sleep(1.0)
        viewer.send_signal(signal.SIGINT)
        _, err = viewer.communicate(timeout=60)
    finally:
        if viewer.poll() is None:
            viewer.kill()
            viewer.wait()
    assert viewer.returncode == 0, err[-2000:]
    rows = {}
    for c in RrdReader(out).stream():
        rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows
    for entity in ("/world/tcp", "/world/robot/panda_link4", "/world/stiffness", "/series/tank_J"):
        assert rows.get(entity) == N, (entity, rows.get(entity), sorted(rows))
