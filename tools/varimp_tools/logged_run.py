"""One lock-step closed-loop run of varimp_plant and varimp_ctrl over a CAN link, the plant writing its
ground truth and the controller its telemetry straight into LCM log files (LCM's file:// provider), so
every step is kept whatever the CPU load. Shared by the experiment runners."""
import json
import os
import pathlib
import subprocess
import time

from varimp_tools import locations


class RunFailed(RuntimeError):
    pass


def run_logged(can_uri, scene, config, logs, plant_args=(), timeout_s=900, ctrl_cmd=None):
    """logs: {"telemetry": path, "ground_truth": path}. Returns the plant's and the controller's JSON summaries.
    ctrl_cmd: the controller's command instead of this install's varimp_ctrl (e.g. [qemu-aarch64, a cross build])."""
    logs = {k: pathlib.Path(logs[k]).resolve() for k in ("telemetry", "ground_truth")}
    for f in logs.values():
        f.unlink(missing_ok=True)
    env = {**os.environ, "LCM_DEFAULT_URL": f"file://{logs['telemetry']}?mode=w"}
    plant = subprocess.Popen([str(locations.program("varimp_plant")), "--can", can_uri, "--lockstep", "--lcm",
                              f"file://{logs['ground_truth']}?mode=w", "--scene", str(scene), *plant_args],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.1)
    ctrl = subprocess.Popen([*(ctrl_cmd or [str(locations.program("varimp_ctrl"))]), "--can", can_uri, "--lockstep", "--config", str(config),
                             "--idle-exit-s", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        p_out, p_err = plant.communicate(timeout=timeout_s)
        c_out, c_err = ctrl.communicate(timeout=60)
    finally:
        for p in (plant, ctrl):
            if p.poll() is None:
                p.kill()
    if plant.returncode != 0:
        raise RunFailed(f"varimp_plant ({scene}): {p_err.strip()}")
    if ctrl.returncode != 0:
        raise RunFailed(f"varimp_ctrl ({config}): {c_err.strip()}")
    return json.loads(p_out.splitlines()[-1]), json.loads(c_out.splitlines()[-1])
