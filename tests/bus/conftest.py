"""Bus tests: the C link, python-can, cantools, candump and LCM on real sockets.

They send multicast and CAN traffic, so they run only inside tests/run_isolated.sh (a network namespace
it creates, or User-Mode Linux with a real vcan0), which sets VARIMP_ISOLATION."""
import contextlib
import json
import os
import pathlib
import subprocess

import can
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]  # varimp_tools and the LCM types come from the venv (make)
# make asan points these at the sanitized build
BIN = pathlib.Path(os.environ.get("VARIMP_BIN_DIR", ROOT / "build" / "bin"))
TESTBIN = pathlib.Path(os.environ.get("VARIMP_TESTBIN_DIR", ROOT / "build" / "tests"))

GROUP, PORT = "239.74.163.2", 43113
URIS = {"socketcan": "socketcan:vcan0", "udpmc": f"udpmc:{GROUP}:{PORT}"}


def pytest_configure(config):
    config.addinivalue_line("markers", "socketcan: needs a real SocketCAN vcan0")
    config.addinivalue_line("markers", "netns_only: needs the host kernel's networking (lossless at 1 kHz)")
    if not os.environ.get("VARIMP_ISOLATION"):
        pytest.exit("tests/bus send multicast and CAN traffic: run them through tests/run_isolated.sh "
                    "(make test-bus), never in the machine's own network namespace", returncode=2)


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


def assert_most_steps(steps, n, share=0.95):
    """In order, none twice, at least share of the n steps: a Python subscriber under load may miss a few
    1 kHz datagrams (tests that need every step use assert_every_step)."""
    assert steps == sorted(set(steps)) and steps[-1] < n
    assert len(steps) >= share * n, f"{len(steps)} of {n} steps"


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


def run_plant_collect(plant_args, ctrl_args, capacity, backend="udpmc", lockstep=True, during=None, summary=None,
                      telemetry=None):
    """Runs varimp_plant (ground truth on LCM) with varimp_ctrl over one CAN backend and returns the
    ground-truth messages. during(lc, got) is called between LCM reads (to inject frames or messages); the
    plant's JSON summary goes into the summary dict if one is given. The controller is the diagnostic
    joint-damping mode unless ctrl_args hold a --config; its telemetry is collected into the telemetry
    list if one is given (else it runs with --no-lcm)."""
    import lcm
    from varimp import ground_truth_t

    lc = lcm.LCM(LCM_URL)
    got = []
    sub = lc.subscribe("VARIMP_GROUND_TRUTH", lambda channel, data: got.append(ground_truth_t.decode(data)))
    sub.set_queue_capacity(capacity)
    if telemetry is not None:
        from varimp import telemetry_t
        tsub = lc.subscribe("VARIMP_TELEMETRY", lambda channel, data: telemetry.append(telemetry_t.decode(data)))
        tsub.set_queue_capacity(capacity)
    if "--config" not in ctrl_args and "--damping" not in ctrl_args:
        ctrl_args = ["--damping", "5", *ctrl_args]
    if telemetry is None:
        ctrl_args = ["--no-lcm", *ctrl_args]
    plant = subprocess.Popen([str(BIN / "varimp_plant"), "--can", URIS[backend], *(["--lockstep"] if lockstep else []),
                              "--lcm", LCM_URL, *plant_args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ctrl = subprocess.Popen([str(BIN / "varimp_ctrl"), "--can", URIS[backend], "--idle-exit-s", "2",
                             *(["--lockstep"] if lockstep else []), *ctrl_args], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "LCM_DEFAULT_URL": LCM_URL})
    try:
        while plant.poll() is None or lc.handle_timeout(200) > 0:
            lc.handle_timeout(5 if during else 50)
            if during and plant.poll() is None:
                during(lc, got)
        out, err = plant.communicate(timeout=60)
        assert plant.returncode == 0, err
        if summary is not None:
            summary.update(json.loads(out.splitlines()[-1]))
        ctrl.wait(timeout=60)
    finally:
        for p in (plant, ctrl):
            if p.poll() is None:
                p.kill()
        lc.unsubscribe(sub)
        if telemetry is not None:
            lc.unsubscribe(tsub)
    return got
