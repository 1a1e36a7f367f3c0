"""One lock-step closed-loop run of varimp_plant and varimp_ctrl over a CAN link, the plant writing its
ground truth and the controller its telemetry straight into LCM log files (LCM's file:// provider), so
every step is kept whatever the CPU load. Shared by the experiment runners."""
import json
import os
import pathlib
import subprocess
import tempfile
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
    # the programs' output goes to files, not pipes: nothing blocks however much they print while we wait
    with tempfile.TemporaryFile("w+") as p_out, tempfile.TemporaryFile("w+") as p_err, \
            tempfile.TemporaryFile("w+") as c_out, tempfile.TemporaryFile("w+") as c_err:
        plant_cmd = [str(locations.program("varimp_plant")), "--can", can_uri, "--lockstep", "--lcm",
                     f"file://{logs['ground_truth']}?mode=w", "--scene", str(scene), *plant_args]
        ctrl_cmd = [*(ctrl_cmd or [str(locations.program("varimp_ctrl"))]), "--can", can_uri, "--lockstep", "--config",
                    str(config), "--idle-exit-s", "1"]
        try:  # a program that cannot be started fails this run, not the caller's experiment
            plant = subprocess.Popen(plant_cmd, stdout=p_out, stderr=p_err, text=True)
        except OSError as e:
            raise RunFailed(f"cannot start {plant_cmd[0]}: {e.strerror}") from None
        time.sleep(0.1)
        try:
            ctrl = subprocess.Popen(ctrl_cmd, stdout=c_out, stderr=c_err, text=True, env=env)
        except OSError as e:
            plant.kill()
            plant.wait()
            raise RunFailed(f"cannot start {ctrl_cmd[0]}: {e.strerror}") from None
        try:
            # a controller that cannot start ends the run at once, with its own reason (not the plant's wait for it)
            deadline = time.monotonic() + timeout_s
            while plant.poll() is None and ctrl.poll() in (None, 0) and time.monotonic() < deadline:
                time.sleep(0.05)
            if plant.poll() is None and ctrl.poll() is None:
                raise RunFailed(f"varimp_plant ({scene}): no end within {timeout_s} s")
            ctrl_failed_first = plant.poll() is None
            if ctrl.poll() is None or ctrl.returncode == 0:
                ctrl.wait(timeout=60)
            plant.wait(timeout=1.0 if ctrl.returncode else 60)
        except subprocess.TimeoutExpired:
            pass
        finally:
            for proc in (plant, ctrl):
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
        text = {}
        for name, f in (("p_out", p_out), ("p_err", p_err), ("c_out", c_out), ("c_err", c_err)):
            f.seek(0)
            text[name] = f.read()
    failures = [("varimp_ctrl", config, ctrl.returncode, text["c_err"]), ("varimp_plant", scene, plant.returncode, text["p_err"])]
    if not ctrl_failed_first:  # whichever failed first says why: the other often only waited for it in vain
        failures.reverse()
    for program, what, rc, err in failures:
        if rc != 0:
            raise RunFailed(f"{program} ({what}): {err.strip() or f'exit status {rc}'}")
    return json.loads(text["p_out"].splitlines()[-1]), json.loads(text["c_out"].splitlines()[-1])
