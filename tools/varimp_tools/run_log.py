"""One reader for a logged closed-loop run (varimp_tools.logged_run): the controller's telemetry and the
plant's ground truth LCM logs as numpy arrays, one row per message, and the telemetry aligned to the ground
truth step it answered. Used by both papers' experiment runners."""
import pathlib

import numpy as np

CHANNELS = {"telemetry": "VARIMP_TELEMETRY", "ground_truth": "VARIMP_GROUND_TRUTH"}


class LogError(RuntimeError):
    pass


def _arrays(messages):
    """Field name -> numpy array over the messages (vectors as rows)."""
    names = messages[0].__slots__
    return {n: np.array([getattr(m, n) for m in messages]) for n in names}


def read_run(logs):
    """logs: {"telemetry": path, "ground_truth": path}. Returns (tm, gt, at): tm and gt are dicts of arrays over
    every telemetry / ground-truth message, at[i] the ground-truth row telemetry row i answered (-1: none)."""
    import lcm
    from varimp import ground_truth_t, telemetry_t
    got = {}
    for key, t in (("telemetry", telemetry_t), ("ground_truth", ground_truth_t)):
        path = pathlib.Path(logs[key])
        if not path.exists():
            raise LogError(f"{path}: missing")
        try:
            msgs = [t.decode(ev.data) for ev in lcm.EventLog(str(path), "r") if ev.channel == CHANNELS[key]]
        except (ValueError, OSError) as e:  # LCM checks the type's fingerprint: a log of another build's type
            raise LogError(f"{path}: cannot decode {CHANNELS[key]} as this build's {t.__name__} ({e}): "
                           "a log written before the message type changed?") from None
        if not msgs:
            raise LogError(f"{path}: no {CHANNELS[key]} messages")
        got[key] = _arrays(msgs)
    tm, gt = got["telemetry"], got["ground_truth"]
    row = {int(s): i for i, s in enumerate(gt["step"])}
    at = np.array([row.get(int(s), -1) for s in tm["plant_step"]])
    return tm, gt, at
