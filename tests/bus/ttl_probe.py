"""Helper of test_lcm_stays_on_the_host.py, run inside the namespaces that test makes (never in the host's own).

ttl_probe.py listen ADDR SECONDS     on the interface with address ADDR, join LCM's default group
                                     239.255.76.67:7667 and count what arrives: LCM datagrams (magic
                                     LC02/LC03) and the control datagram; prints JSON, exits when the control
                                     datagram came (plus 0.3 s) or after SECONDS
ttl_probe.py session BIN ADDR [URL]  a 1 s lock-step run of varimp_plant and varimp_ctrl (udpmc, the
                                     controller's telemetry on LCM's default URL: LCM_DEFAULT_URL unset; or
                                     on URL), telemetry counted by a subscriber here on the same URL; then
                                     one control datagram with TTL 1 to the group from ADDR; prints JSON
"""

import json
import os
import socket
import subprocess
import sys
import time

GROUP, PORT = "239.255.76.67", 7667
CONTROL = b"varimp-ttl-control"


def listen(addr, seconds):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("", PORT))
    s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, socket.inet_aton(GROUP) + socket.inet_aton(addr))
    s.settimeout(0.1)
    print(json.dumps({"ready": True}), flush=True)
    lcm_datagrams, control, end = 0, False, time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            data, _ = s.recvfrom(65536)
        except socket.timeout:
            continue
        if data == CONTROL:
            control, end = True, min(end, time.monotonic() + 0.3)
        elif data[:4] in (b"LC02", b"LC03"):
            lcm_datagrams += 1
    print(json.dumps({"lcm_datagrams": lcm_datagrams, "control": control}), flush=True)


def session(bin_dir, addr, url=None):
    import lcm

    env = {k: v for k, v in os.environ.items() if k != "LCM_DEFAULT_URL"}
    if url:
        env["LCM_DEFAULT_URL"] = url
    lc = lcm.LCM(url) if url else lcm.LCM()  # the controller's URL
    got = []
    sub = lc.subscribe("VARIMP_TELEMETRY", lambda channel, data: got.append(len(data)))
    sub.set_queue_capacity(5000)
    uri = "udpmc:239.74.163.9:43119"
    plant = subprocess.Popen(
        [os.path.join(bin_dir, "varimp_plant"), "--can", uri, "--lockstep", "--duration-s", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    ctrl = subprocess.Popen(
        [os.path.join(bin_dir, "varimp_ctrl"), "--can", uri, "--lockstep", "--idle-exit-s", "2", "--damping", "5"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        while plant.poll() is None or lc.handle_timeout(200) > 0:
            lc.handle_timeout(50)
        ctrl.wait(timeout=30)
    finally:
        for p in (plant, ctrl):
            if p.poll() is None:
                p.kill()
                p.wait()
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
    tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(addr))
    for _ in range(3):
        tx.sendto(CONTROL, (GROUP, PORT))
        time.sleep(0.05)
    print(
        json.dumps({"telemetry_here": len(got), "plant_rc": plant.returncode, "ctrl_rc": ctrl.returncode}), flush=True
    )


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "listen":
        listen(sys.argv[2], float(sys.argv[3]))
    elif len(sys.argv) in (4, 5) and sys.argv[1] == "session":
        session(*sys.argv[2:])
    else:
        sys.exit(__doc__)
