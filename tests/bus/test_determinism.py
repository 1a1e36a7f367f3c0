"""Lock-step runs are deterministic: the same seed gives the same logs whatever the worker count and however
long the controller is held up and whichever bus carries the frames, byte for byte in every ground-truth message and
in every telemetry field
but the one that reads the wall clock (step_time_us: how long the step took). In lock-step the controller's
clock is the plant's: telemetry utime_us is the state's step x 1 ms, and 1 step in 10 is timed."""

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import BIN, ROOT
from varimp_tools import run_log
from varimp_tools.logged_run import SHM_DIR, run_logged

WALL_CLOCK = {"telemetry": {"step_time_us"}, "ground_truth": set()}


def records(path, key):
    """Every message of the log's channel for key as one structured array of its wire bytes."""
    evs, raw = run_log.events(path)
    mine = [(off, n) for ch, off, n, _ in evs if ch == run_log.CHANNELS[key]]
    return np.frombuffer(
        b"".join(raw[off : off + n] for off, n in mine), dtype=run_log.wire_dtype(run_log.types()[key])
    )


def assert_lockstep_clock(tm, what):
    """Lock-step telemetry: utime_us is the plant's time, and only the steps answered 0, 10, 20, ... are timed."""
    assert np.array_equal(tm["utime_us"], 1000 * tm["plant_step"]), what
    timed = np.flatnonzero(np.isfinite(tm["step_time_us"]))
    assert np.array_equal(timed, np.arange(0, len(tm), 10)), (what, timed[:5])
    assert np.all(tm["step_time_us"][timed] > 0), what


def assert_same_logs(a, b, what):
    for key in ("ground_truth", "telemetry"):
        ra, rb = records(a[key], key), records(b[key], key)
        assert len(ra) == len(rb) > 1000, (what, key, len(ra), len(rb))
        if key == "telemetry":
            assert_lockstep_clock(ra, what)
            assert_lockstep_clock(rb, what)
        for name in ra.dtype.names:
            if name in WALL_CLOCK[key]:
                continue
            differ = np.flatnonzero([x.tobytes() != y.tobytes() for x, y in zip(ra[name], rb[name])])
            assert len(differ) == 0, f"{what}: {key}.{name} differs first in message {differ[0]} of {len(ra)}"


def experiment(out, workers):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "varimp_tools.guided_experiment",
            "run",
            "--experiment",
            "field_nonrep",
            "--subjects",
            "1",
            "--trials",
            "2",
            "--workers",
            str(workers),
            "--no-rrd",
            "--out",
            str(out),
        ],
        check=True,
        capture_output=True,
        text=True,
        timeout=600,
    )
    return {
        p.name.split(".")[0]: {
            k: out / "runs" / f"{p.name.split('.')[0]}.{k}.lcmlog" for k in ("telemetry", "ground_truth")
        }
        for p in sorted((out / "runs").glob("*.scene.toml"))
    }


@pytest.mark.netns_only  # a multicast run of its own per worker: lossless on the host kernel
def test_the_worker_count_changes_no_byte(tmp_path):
    serial, parallel = experiment(tmp_path / "w1", 1), experiment(tmp_path / "w2", 2)
    assert sorted(serial) == sorted(parallel) and len(serial) == 6
    for name in serial:
        assert_same_logs(serial[name], parallel[name], name)


@pytest.mark.netns_only
def test_a_controller_held_up_changes_no_byte(tmp_path):
    """SIGSTOP holds the controller for 300 ms (longer than the 100 ms wrench timeout) in the middle of a
    guided run: in lock-step the plant waits, and the controller's dead-man on the human's force counts the
    plant's time, not the wall clock, so nothing in the run changes."""
    scene = ROOT / "sim_plant" / "scenes" / "field_linear.toml"
    config = ROOT / "firmware" / "app" / "configs" / "paper2" / "field_nonrep_adaptive.toml"
    # the wrapper passes on the SIGTERM that ends the controller after the plant's last step (run_logged)
    held = [
        "sh",
        "-c",
        '"$0" "$@" & c=$!; trap "kill -TERM $c" TERM; sleep 0.4; kill -STOP $c; sleep 0.3; kill -CONT $c; '
        "wait $c; rc=$?; if [ $rc -gt 128 ]; then wait $c; rc=$?; fi; exit $rc",
        str(BIN / "varimp_ctrl"),
    ]
    logs = {}
    for name, ctrl_cmd in (("free", None), ("held", held)):
        logs[name] = {k: tmp_path / f"{name}.{k}.lcmlog" for k in ("telemetry", "ground_truth")}
        plant, ctrl = run_logged("udpmc:239.74.163.2:43151", scene, config, logs[name], ctrl_cmd=ctrl_cmd)
        assert plant["commands"] == plant["steps"] and plant["brake_step"] == -1, (name, plant)
    assert_same_logs(logs["free"], logs["held"], "held 300 ms")


@pytest.mark.netns_only
def test_the_bus_changes_no_byte(tmp_path):
    """The same run over udp_multicast and over shared memory (the experiments' default bus): the frames are
    the same CAN frames, so the logs are too; and the shm segment is gone after the run."""
    scene = ROOT / "sim_plant" / "scenes" / "field_linear.toml"
    config = ROOT / "firmware" / "app" / "configs" / "paper2" / "field_rep_ilc.toml"
    logs = {}
    for name, uri in (("udpmc", "udpmc:239.74.163.2:43152"), ("shm", f"shm:determinism-{os.getpid()}")):
        logs[name] = {k: tmp_path / f"{name}.{k}.lcmlog" for k in ("telemetry", "ground_truth")}
        plant, ctrl = run_logged(uri, scene, config, logs[name])
        assert plant["commands"] == plant["steps"] == ctrl["answered"] and plant["brake_step"] == -1, (
            name,
            plant,
            ctrl,
        )
    assert not (SHM_DIR / f"varimp-can-determinism-{os.getpid()}").exists()
    assert_same_logs(logs["udpmc"], logs["shm"], "udpmc against shm")


def run_ordered(tmp_path, name, ctrl_first):
    """A carving run (the human presses on the surface from step 0, so step 0's wrench is not zero) with the
    controller started 0.3 s before the plant (it hears the plant's first frames) or after it (it hears only
    the repeated first state)."""
    scene = ROOT / "sim_plant" / "scenes" / "carving.toml"
    config = ROOT / "firmware" / "app" / "configs" / "paper2" / "field_nonrep_adaptive.toml"
    logs = {k: tmp_path / f"{name}.{k}.lcmlog" for k in ("telemetry", "ground_truth")}
    uri = f"shm:order-{os.getpid()}-{name}"
    plant_cmd = [
        str(BIN / "varimp_plant"),
        "--can",
        uri,
        "--lockstep",
        "--lcm",
        f"file://{logs['ground_truth']}?mode=w",
        "--scene",
        str(scene),
        "--duration-s",
        "3",
    ]
    ctrl_cmd = [str(BIN / "varimp_ctrl"), "--can", uri, "--lockstep", "--config", str(config), "--idle-exit-s", "1"]
    env = {**os.environ, "LCM_DEFAULT_URL": f"file://{logs['telemetry']}?mode=w"}
    try:
        first = subprocess.Popen(ctrl_cmd if ctrl_first else plant_cmd, env=env, stdout=subprocess.DEVNULL)
        time.sleep(0.3)
        second = subprocess.Popen(plant_cmd if ctrl_first else ctrl_cmd, env=env, stdout=subprocess.DEVNULL)
        assert first.wait(timeout=120) == 0 and second.wait(timeout=120) == 0
    finally:
        (SHM_DIR / f"varimp-can-{uri[4:]}").unlink(missing_ok=True)
    return logs


@pytest.mark.netns_only  # shm needs /dev/shm, which the UML guest of the vcan pass does not have
def test_the_start_order_changes_no_byte(tmp_path):
    """Whether the controller hears the plant's first frames (it started first) or only the repeated first
    state (it started later) changes nothing: wrenches count from step 1's on in lock-step."""
    early, late = run_ordered(tmp_path, "early", True), run_ordered(tmp_path, "late", False)
    assert_same_logs(early, late, "controller first against plant first")


@pytest.mark.netns_only  # shm needs /dev/shm, which the UML guest of the vcan pass does not have
def test_a_mujoco_run_is_the_same_run_twice_and_follows_the_ode_run(tmp_path):
    """Lock-step on the plant's MuJoCo engine is as reproducible as on ODE (the same logs twice), and the closed loop
    on it stays with ODE's: paper 2's field with the ILC law, the TCP within 1 mm of the ODE run's over 5 s."""
    scene = ROOT / "sim_plant" / "scenes" / "field_linear.toml"
    config = ROOT / "firmware" / "app" / "configs" / "paper2" / "field_rep_ilc.toml"
    logs = {}
    for name, engine in (("mujoco_a", "mujoco"), ("mujoco_b", "mujoco"), ("ode", "ode")):
        logs[name] = {k: tmp_path / f"{name}.{k}.lcmlog" for k in ("telemetry", "ground_truth")}
        plant, ctrl = run_logged(
            f"shm:engines-{os.getpid()}", scene, config, logs[name], ("--duration-s", "5"), engine=engine
        )
        assert plant["engine"] == engine
        assert plant["commands"] == plant["steps"] == ctrl["answered"] == 5000 and plant["brake_step"] == -1
    assert_same_logs(logs["mujoco_a"], logs["mujoco_b"], "mujoco twice")
    tcp = {n: records(logs[n]["ground_truth"], "ground_truth")["O_p_TCP_m"] for n in ("mujoco_a", "ode")}
    apart = np.abs(tcp["mujoco_a"] - tcp["ode"]).max()
    travel = np.abs(tcp["ode"] - tcp["ode"][0]).max()
    print(
        f"closed loop, MuJoCo against ODE: TCP within {1e3 * apart:.3f} mm over 5 s (it travels {1e3 * travel:.0f} mm)"
    )
    assert travel > 0.02 and apart < 1e-3
