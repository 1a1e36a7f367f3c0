"""Bus tests: the C link, python-can, cantools, candump and LCM on real sockets.

They send multicast and CAN traffic, so they run only inside tests/run_isolated.sh (a network namespace
it creates, or User-Mode Linux with a real vcan0), which sets VARIMP_ISOLATION."""
import contextlib
import json
import os
import pathlib
import subprocess
import sys

import can
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT / "build" / "gen" / "lcm" / "python"))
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
