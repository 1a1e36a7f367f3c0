"""Writes the recorded closed-loop inputs the M7 golden-vector replay feeds the control core: the joint
states (and the human force) the controller received in a lock-step run, as the CAN signals' raw counts
(q 1e-6 rad, dq 1e-5 rad/s, F 1e-3 N: the DBC's factors, so the values are exactly what the controller
decoded), one line per step, each line the difference from the previous one, xz-compressed.

    python tests/m7/record_trajectory.py out/door/case1.telemetry.lcmlog tests/m7/door_case1.steps.xz
    python tests/m7/record_trajectory.py out/demo_field_nonrep/runs/s1_t1_adaptive.telemetry.lcmlog \\
        tests/m7/guided_s1_t1.steps.xz --force --steps 3000
"""

import argparse
import lzma
import pathlib

import numpy as np

from varimp import telemetry_t
from varimp_tools import run_log


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("telemetry", help="the controller's telemetry LCM log of the run")
    ap.add_argument("out", help="the recording (.xz)")
    ap.add_argument("--force", action="store_true", help="also the human force (guided runs)")
    ap.add_argument("--steps", type=int, help="only the first N steps")
    a = ap.parse_args()
    tm = run_log.messages(a.telemetry, run_log.CHANNELS["telemetry"], telemetry_t)
    cols = [(tm["q_rad"], 1e6), (tm["dq_rad_s"], 1e5)] + ([(tm["O_F_human_N"], 1e3)] if a.force else [])
    counts = np.hstack([np.rint(v * f).astype(np.int64) for v, f in cols])[: a.steps]
    for v, f in cols:  # the values are whole counts times the DBC factor, as the codec decodes them: nothing is lost
        assert np.array_equal(np.rint(v * f)[: a.steps] * (1.0 / f), v[: a.steps]), "not whole CAN counts"
    deltas = np.diff(counts, axis=0, prepend=0)
    text = (
        f"# varimp recorded steps: {len(counts)} x {counts.shape[1]} counts (q 1e-6 rad, dq 1e-5 rad/s"
        + (", F 1e-3 N" if a.force else "")
        + "), deltas from the previous line\n"
    )
    text += "\n".join(" ".join(map(str, row)) for row in deltas) + "\n"
    pathlib.Path(a.out).write_bytes(lzma.compress(text.encode()))
    print(f"{a.out}: {len(counts)} steps, {pathlib.Path(a.out).stat().st_size} bytes")


if __name__ == "__main__":
    main()
