"""One lock-step closed-loop run of varimp_plant and varimp_ctrl over a CAN link, the plant writing its
ground truth and the controller its telemetry straight into LCM log files (LCM's file:// provider), so
every step is kept whatever the CPU load. Shared by the experiment runners."""

import os
import pathlib
import queue
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

from varimp_tools import locations, run_summary


class RunFailed(RuntimeError):
    pass


BUSES = ("shm", "udpmc")
AUTH_KEY_HELP = "authenticated frames: both programs of every run take this --auth-key file (varimp-keygen makes one)"
ENGINES = ("ode", "mujoco")
ENGINE_HELP = "the plant's physics engine of every run (varimp_plant --engine; default: %(default)s)"
SHM_DIR = pathlib.Path("/dev/shm")  # where shm_open keeps "shm:NAME"'s segment, varimp-can-NAME (firmware/io/can_shm.c)


def bus_uri(kind, slot, ttl=1):
    """The CAN link of run slot `slot` (a pool's worker, a sweep's job): its own bus, so that concurrent runs never
    hear each other. shm (shared memory between the run's two programs; no network, the fast one) or udpmc
    (udp_multicast on a port of its own, 43113 + slot; run it inside a network namespace, TTL 0 keeps it on this
    host). Slots in use: the experiment pools 0.., the stance study 100.., a sweep's run i 1000 + i."""
    if kind == "shm":
        return f"shm:run{os.getpid()}-{slot}"
    if kind == "udpmc":
        return f"udpmc:239.74.163.2:{43113 + slot % 20000}" + (f":{ttl}" if ttl != 1 else "")
    raise ValueError(f"bus must be one of {', '.join(BUSES)}, not {kind!r}")


def map_on_buses(fn, items, workers, kind, first_slot=0):
    """fn(item, can_uri) for every item, `workers` at a time, each call on a bus of its own (bus_uri(kind,
    first_slot + w) for w < workers): two calls at a time never share one. The results in the items' order."""
    free = queue.Queue()
    for w in range(workers):
        free.put(bus_uri(kind, first_slot + w))

    def on_a_bus(item):
        can_uri = free.get()
        try:
            return fn(item, can_uri)
        finally:
            free.put(can_uri)

    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(on_a_bus, items))


def remove_bus(can_uri):
    """The shm segment of a run that is over (its two programs are gone); other buses leave nothing behind. A
    faulty:OPTIONS:URI is its URI's bus."""
    if can_uri.startswith("faulty:"):
        can_uri = can_uri.split(":", 2)[2]
    if can_uri.startswith("shm:"):
        (SHM_DIR / f"varimp-can-{can_uri[4:]}").unlink(missing_ok=True)


def run_logged(
    can_uri, scene, config, logs, plant_args=(), timeout_s=900, ctrl_cmd=None, auth_key=None, ctrl_uri=None, engine=None
):
    """logs: {"telemetry": path, "ground_truth": path}. Returns the plant's and the controller's JSON summaries.
    ctrl_cmd: the controller's command instead of this install's varimp_ctrl (e.g. [qemu-aarch64, a cross build]);
    a wrapper must pass SIGTERM on to the controller (exec does), which ends it after the plant's last step.
    auth_key: the --auth-key file of both programs (authenticated frames; None: without). ctrl_uri: the
    controller's link when it differs from the plant's (e.g. another fault model on the same bus). engine: the
    plant's --engine (None: its default, ode). An shm bus is removed when the run is over."""
    auth = ("--auth-key", str(auth_key)) if auth_key else ()
    plant_args = (*plant_args, "--engine", engine) if engine else tuple(plant_args)
    ctrl_args = (*auth, "--can", ctrl_uri) if ctrl_uri else auth  # a later --can wins
    try:
        return _run_logged(can_uri, scene, config, logs, (*plant_args, *auth), timeout_s, ctrl_cmd, ctrl_args)
    finally:
        remove_bus(can_uri)


def _commands(can_uri, scene, config, logs, plant_args, ctrl_cmd, ctrl_args):
    """The plant's and the controller's command lines of one lock-step run."""
    plant_cmd = [
        str(locations.program("varimp_plant")),
        "--can",
        can_uri,
        "--lockstep",
        "--lcm",
        f"file://{logs['ground_truth']}?mode=w",
        "--scene",
        str(scene),
        *plant_args,
    ]
    ctrl_cmd = [
        *(ctrl_cmd or [str(locations.program("varimp_ctrl"))]),
        "--can",
        can_uri,
        "--lockstep",
        "--config",
        str(config),
        "--idle-exit-s",
        "1",
        *ctrl_args,
    ]
    return plant_cmd, ctrl_cmd


def _run_logged(can_uri, scene, config, logs, plant_args, timeout_s, ctrl_cmd, ctrl_args):
    logs = {k: pathlib.Path(logs[k]).resolve() for k in ("telemetry", "ground_truth")}
    for f in logs.values():
        f.unlink(missing_ok=True)
    env = {**os.environ, "LCM_DEFAULT_URL": f"file://{logs['telemetry']}?mode=w"}
    # the programs' output goes to files, not pipes: nothing blocks however much they print while we wait
    with (
        tempfile.TemporaryFile("w+") as p_out,
        tempfile.TemporaryFile("w+") as p_err,
        tempfile.TemporaryFile("w+") as c_out,
        tempfile.TemporaryFile("w+") as c_err,
    ):
        plant_cmd, ctrl_cmd = _commands(can_uri, scene, config, logs, plant_args, ctrl_cmd, ctrl_args)
        try:  # a program that cannot be started fails this run, not the caller's experiment
            plant = subprocess.Popen(plant_cmd, stdout=p_out, stderr=p_err, text=True)
        except OSError as e:
            raise RunFailed(f"cannot start {plant_cmd[0]}: {e.strerror}") from None
        # no wait for the plant: it repeats its first state every 10 ms until a controller answers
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
                time.sleep(0.01)
            if plant.poll() is None and ctrl.poll() is None:
                raise RunFailed(f"varimp_plant ({scene}): no end within {timeout_s} s")
            ctrl_failed_first = plant.poll() is None
            if plant.returncode not in (None, 0) and ctrl.poll() is None:
                ctrl.terminate()  # the plant failed: nothing will answer the controller (its own reason is the plant's)
            if plant.returncode == 0 and ctrl.poll() is None:
                # in lock-step the plant ends only after the command for its last state came: the controller has
                # answered every step and is told to stop (it ends the step it is in, writes its summary, exits 0)
                # instead of waiting out --idle-exit-s, the fallback should it not hear this
                ctrl.terminate()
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
    failures = [
        ("varimp_ctrl", config, ctrl.returncode, text["c_err"]),
        ("varimp_plant", scene, plant.returncode, text["p_err"]),
    ]
    if not ctrl_failed_first:  # whichever failed first says why: the other often only waited for it in vain
        failures.reverse()
    for program, what, rc, err in failures:
        if rc != 0:
            raise RunFailed(f"{program} ({what}): {err.strip() or f'exit status {rc}'}")
    return run_summary.from_stdout("plant", text["p_out"]), run_summary.from_stdout("ctrl", text["c_out"])
