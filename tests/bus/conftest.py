"""Bus tests: the C link, python-can, cantools, candump and LCM on real sockets.

They send multicast and CAN traffic, so they run only inside tests/run_isolated.sh (a network namespace
it creates, or User-Mode Linux with a real vcan0), which sets VARIMP_ISOLATION."""

import contextlib
import json
import os
import pathlib
import shutil
import subprocess

import can
import pytest

from varimp_tools import run_summary

ROOT = pathlib.Path(__file__).resolve().parents[2]  # varimp_tools and the LCM types come from the venv (make)
# make asan points these at the sanitized build
BIN = pathlib.Path(os.environ.get("VARIMP_BIN_DIR", ROOT / "build" / "bin"))
TESTBIN = pathlib.Path(os.environ.get("VARIMP_TESTBIN_DIR", ROOT / "build" / "tests"))

GROUP, PORT = "239.74.163.2", 43113
URIS = {"socketcan": "socketcan:vcan0", "udpmc": f"udpmc:{GROUP}:{PORT}"}


def pytest_configure(config):
    config.addinivalue_line("markers", "socketcan: needs a real SocketCAN vcan0")
    # real-time runs need a scheduler that keeps 1 kHz (UML's one CPU runs every process and its kernel); the
    # lock-step scene tests check the physics, not the bus, so the faster of the two passes runs them
    config.addinivalue_line("markers", "netns_only: runs in the network-namespace pass only (real time, or physics)")
    config.addinivalue_line(
        "markers", f"realtime: a run on the wall clock; up to {REALTIME_RERUNS} reruns when it fails"
    )
    if not os.environ.get("VARIMP_ISOLATION"):
        pytest.exit(
            "tests/bus send multicast and CAN traffic: run them through tests/run_isolated.sh "
            "(make test-bus), never in the machine's own network namespace",
            returncode=2,
        )


# A real-time run on this VM can fail without a fault of ours: the hypervisor stalls a process for 20-50 ms at
# times, even under SCHED_FIFO (2026-12-21, idle: 3 of 3,600 1-ms sleeps woke 20-28 ms late; while the bus tests
# ran, 17 of 2,400 over 20 ms), longer than the watchdogs and deadlines these tests check. A real-time test is
# rerun up to twice, a second apart, and every rerun is reported (make test-bus lists them: pytest -rR); a
# defect that fails a test on every run still fails it. Lock-step tests are deterministic and never rerun.
REALTIME_RERUNS = 2


def pytest_collection_modifyitems(items):
    for item in items:
        if item.get_closest_marker("realtime"):
            item.add_marker(pytest.mark.flaky(reruns=REALTIME_RERUNS, reruns_delay=1))


@pytest.fixture(params=[pytest.param("socketcan", marks=pytest.mark.socketcan), "udpmc"])
def backend(request):
    return request.param


@contextlib.contextmanager
def python_bus(backend):
    if backend == "socketcan":
        bus = can.Bus(interface="socketcan", channel="vcan0", fd=True)
    else:
        bus = can.Bus(interface="udp_multicast", channel=GROUP, port=PORT, fd=True)
    try:
        yield bus
    finally:
        bus.shutdown()


def run_probe(*args, timeout=30):
    r = subprocess.run([str(BIN / "varimp_canprobe"), *args], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"varimp_canprobe {' '.join(args)} failed: {r.stderr}"
    return [json.loads(line) for line in r.stdout.splitlines()]


LCM_URL = "udpm://239.255.76.67:7667?ttl=0"


def assert_every_step(steps, n):
    assert steps == list(range(n))


def write_scene(text):
    """A scene file for one test (in a fresh temporary directory, removed at exit)."""
    import atexit
    import shutil
    import tempfile

    d = tempfile.mkdtemp(prefix="varimp-scene-")
    atexit.register(shutil.rmtree, d, True)
    path = pathlib.Path(d) / "scene.toml"
    path.write_text(text)
    return str(path)


def run_plant_collect(
    plant_args, ctrl_args, capacity=10000, backend="udpmc", lockstep=True, during=None, summary=None, telemetry=None
):
    """Runs varimp_plant with varimp_ctrl over one CAN backend and returns the plant's ground-truth messages.
    The controller is the diagnostic joint-damping mode unless ctrl_args hold a --config; its telemetry is
    collected into the telemetry list if one is given (else it runs with --no-lcm). during(lc, running) is
    called between reads while the plant runs (to inject frames or LCM messages once running is true, i.e.
    the plant steps); the plant's JSON summary goes into the summary dict if one is given.

    Lock-step: both programs write their messages to LCM log files (LCM's file:// provider, as the
    experiment runner does), read when the run is over: every step, however fast the loop runs. Live over
    udpm a Python subscriber cannot keep up with a lock-step loop at 20-30 k steps/s on 2 CPUs that the
    two programs keep busy (one CI run lost 31 % of a carving run). Real time: ground truth and telemetry
    come live over LCM udpm with ttl=0 (1 kHz, a queue of capacity messages per channel; lock-step ignores it)."""
    import tempfile

    import lcm

    from varimp import ground_truth_t, telemetry_t

    decoders = {"VARIMP_GROUND_TRUTH": ground_truth_t.decode, "VARIMP_TELEMETRY": telemetry_t.decode}
    got = []
    sink = {"VARIMP_GROUND_TRUTH": got, "VARIMP_TELEMETRY": telemetry}  # where each channel's messages go
    logs = pathlib.Path(tempfile.mkdtemp(prefix="varimp-run-"))
    gt_log, tm_log = logs / "ground_truth.lcm", logs / "telemetry.lcm"
    lc = lcm.LCM(LCM_URL)
    subs = []
    if not lockstep:
        for channel, dest in sink.items():
            if dest is not None:
                subs.append(lc.subscribe(channel, lambda ch, data: sink[ch].append(decoders[ch](data))))
                subs[-1].set_queue_capacity(capacity)
    if "--config" not in ctrl_args and "--damping" not in ctrl_args:
        ctrl_args = ["--damping", "5", *ctrl_args]
    if telemetry is None:
        ctrl_args = ["--no-lcm", *ctrl_args]
    lcm_out = (lambda log: f"file://{log}?mode=w") if lockstep else (lambda log: LCM_URL)
    plant = subprocess.Popen(
        [
            str(BIN / "varimp_plant"),
            "--can",
            URIS[backend],
            *(["--lockstep"] if lockstep else []),
            "--lcm",
            lcm_out(gt_log),
            *plant_args,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    ctrl = subprocess.Popen(
        [
            str(BIN / "varimp_ctrl"),
            "--can",
            URIS[backend],
            "--idle-exit-s",
            "2",
            *(["--lockstep"] if lockstep else []),
            *ctrl_args,
        ],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "LCM_DEFAULT_URL": lcm_out(tm_log)},
    )
    # lock-step: the plant steps once its log holds a message (the first state waits for a controller)
    running = (lambda: gt_log.exists() and gt_log.stat().st_size > 0) if lockstep else (lambda: bool(got))
    try:
        while plant.poll() is None or (not lockstep and lc.handle_timeout(200) > 0):
            lc.handle_timeout(5 if during else 50)
            if during and plant.poll() is None:
                during(lc, running())
        out, err = plant.communicate(timeout=60)
        assert plant.returncode == 0, err
        if summary is not None:
            summary.update(run_summary.from_stdout("plant", out))
        if lockstep and ctrl.poll() is None:
            ctrl.terminate()  # it has answered the last state: it ends the step it is in and exits 0
        assert ctrl.wait(timeout=60) == 0
        if lockstep:
            for log in (gt_log, tm_log):
                if log.exists():
                    for event in lcm.EventLog(str(log), "r"):
                        if sink.get(event.channel) is not None:
                            sink[event.channel].append(decoders[event.channel](event.data))
    finally:
        for p in (plant, ctrl):
            if p.poll() is None:
                p.kill()
                p.wait()
        for sub in subs:
            lc.unsubscribe(sub)
        shutil.rmtree(logs, ignore_errors=True)
    return got
