"""LCM traffic stays on the host by default: the controller's telemetry on LCM's default URL (ttl=0) reaches a
subscriber on the same host and never the wire. The test makes two network namespaces joined by a veth pair
(a host and its LAN neighbour, multicast routed over the link) and removes them: a 1 s lock-step run in the
first publishes about 1000 telemetry messages, which its own subscriber receives; the neighbour, joined to
LCM's group on the link, receives none of them, but does receive a control datagram sent with TTL 1 (so the
link carries multicast), and the same run with the URL's ttl set to 1 reaches it (so the test can fail)."""

import json
import os
import subprocess
import sys

import pytest

from conftest import BIN

pytestmark = pytest.mark.netns_only
HERE = os.path.dirname(os.path.abspath(__file__))


def ip(*args):
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


@pytest.fixture
def host_and_neighbour():
    a, b = f"varimp-ttl-a-{os.getpid()}", f"varimp-ttl-b-{os.getpid()}"
    try:
        ip("netns", "add", a)
        ip("netns", "add", b)
        ip("-n", a, "link", "add", "va", "type", "veth", "peer", "name", "vb", "netns", b)
        for ns, dev, addr in ((a, "va", "10.251.0.1"), (b, "vb", "10.251.0.2")):
            ip("-n", ns, "addr", "add", f"{addr}/24", "dev", dev)
            ip("-n", ns, "link", "set", dev, "up")
            ip("-n", ns, "link", "set", "lo", "up")
            ip("-n", ns, "route", "add", "224.0.0.0/4", "dev", dev)
        yield a, b
    finally:
        for ns in (a, b):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


@pytest.mark.parametrize("url", [None, "udpm://239.255.76.67:7667?ttl=1"], ids=["default", "ttl1"])
def test_default_lcm_telemetry_never_leaves_the_host(host_and_neighbour, url):
    a, b = host_and_neighbour
    probe = os.path.join(HERE, "ttl_probe.py")
    env = {**os.environ, "PYTHONPATH": os.environ.get("PYTHONPATH", "")}
    listener = subprocess.Popen(
        ["ip", "netns", "exec", b, sys.executable, probe, "listen", "10.251.0.2", "60"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert json.loads(listener.stdout.readline()) == {"ready": True}, listener.stderr.read()
        run = subprocess.run(
            [
                "ip",
                "netns",
                "exec",
                a,
                sys.executable,
                probe,
                "session",
                str(BIN),
                "10.251.0.1",
                *([url] if url else []),
            ],
            capture_output=True,
            text=True,
            timeout=120,
            env=env,
        )
        assert run.returncode == 0, run.stderr
        here = json.loads(run.stdout.splitlines()[-1])
        out, err = listener.communicate(timeout=90)
    finally:
        if listener.poll() is None:
            listener.kill()
            listener.wait()
    there = json.loads(out.splitlines()[-1])
    print(
        f"telemetry on {url or 'LCM' + chr(39) + 's default URL'}: {here['telemetry_here']} messages on the host, "
        f"{there['lcm_datagrams']} LCM datagrams on the neighbour; TTL-1 control datagram arrived: {there['control']}"
    )
    assert here["plant_rc"] == 0 and here["ctrl_rc"] == 0, here
    # 1000 steps, each published; a Python subscriber drops bursts on a loaded 2-core machine (961-1000 seen)
    assert here["telemetry_here"] >= 500, here
    assert there["control"], there  # the link carries multicast
    if url is None:
        assert there["lcm_datagrams"] == 0, there  # but not ttl=0 LCM
    else:
        assert there["lcm_datagrams"] >= 500, there  # ttl=1 leaves the host: what the default prevents
