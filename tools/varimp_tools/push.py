"""Push the robot from a script: python-can FtWrench frames (the DBC's F/T-sensor frame, Source 1 =
CAN script) with the human's force at the TCP in the base frame O.

    python -m varimp_tools.push --interface socketcan --channel vcan0 constant --force 0 10 0 --duration-s 2
    python -m varimp_tools.push ... csv profile.csv          (columns t_s, fx_N, fy_N, fz_N; header line)
    python -m varimp_tools.push ... operator --target circle (paper 2's eq. 2 arm, reading the TCP from
                                                             varimp_ctrl's telemetry over LCM)

The plant applies what it receives for its scene's human.can_timeout_ms (sim_plant/scenes/push_can.toml)
and the controller reads the same frames. Frames go out at --rate-hz (default 100); when the script
ends the frames stop, and the plant's dead-man drops the push. Forces are bounded at 500 N per axis (the
plant refuses more than its scene's human.max_force_N, 100 N by default).
With --auth-key FILE (the key of the plant and controller) every frame is followed by its AuthTag
(firmware/protocol/frame_auth.h); the script first waits for an authentic JointState, whose session it uses.
Exit status: 0 sent; 1 a bad profile file, a bus that cannot be opened or no authentic JointState; 2 a bad
argument (a key file that cannot serve is one)."""

import argparse
import csv
import io
import math
import sys
import time

import numpy as np

from varimp_tools import add_version, frame_auth, protocol, textfile

MAX_FORCE_N = 500.0  # per axis, for every command (the plant's own bound is lower: scene human.max_force_N)
MAX_DURATION_S = 3600.0


def fail(msg, status=2):
    """Exit with msg: status 2 for a bad argument, 1 for a bad file or a bus that cannot be opened."""
    print(f"push: {msg}", file=sys.stderr)
    sys.exit(status)


def bus_args(a, ap):
    """(interface, channel, port, ttl) from --can URI, or from the older --interface/--channel/--port."""
    old = (a.interface, a.channel, a.port) != (None, None, None)
    if a.can and old:
        ap.error("--can replaces --interface/--channel/--port: give one form")
    if not old:
        try:
            return protocol.parse_can_uri(a.can or "socketcan:vcan0")
        except ValueError as e:
            ap.error(str(e))
    interface = a.interface or "socketcan"
    udp = interface == "udp_multicast"
    return interface, a.channel or "vcan0", (a.port or 43113) if udp else None, 1 if udp else None


def open_bus(interface, channel, port, ttl):
    import can

    try:
        if interface == "socketcan":
            return can.Bus(interface="socketcan", channel=channel, fd=True)
        return can.Bus(interface="udp_multicast", channel=channel, port=port, hop_limit=ttl, fd=True)
    except (OSError, can.CanError) as e:
        fail(f"cannot open {interface} channel {channel}: {e}", 1)


class Sender:
    """FtWrench frames on the bus; with auth (frame_auth.Auth) each followed by its tag, after the plant's Session
    is heard (wait_session) and following the latest JointState's Count."""

    def __init__(self, bus, auth=None):
        import can

        self.can, self.bus, self.db, self.counter, self.auth = can, bus, protocol.load_dbc(), 0, auth
        self.frame_id = self.db.get_message_by_name("FtWrench").frame_id

    def follow(self, timeout_s=0.0):
        """What the bus holds (and, the first time, up to timeout_s for it) through the authentication."""
        msg = self.bus.recv(timeout=timeout_s)
        while msg is not None:
            self.auth.observe(msg.arbitration_id, msg.data)
            msg = self.bus.recv(timeout=0)

    def wait_session(self, wait_s):
        deadline = time.monotonic() + wait_s
        while self.auth.session is None and time.monotonic() < deadline:
            self.follow(0.05)
        if self.auth.session is None:
            fail(
                f"no authentic JointState within {wait_s:g} s: is varimp_plant running on this bus with the same "
                "--auth-key?",
                1,
            )

    def out(self, frame_id, data):
        msg = self.can.Message(
            arbitration_id=frame_id, data=data, is_fd=True, bitrate_switch=True, is_extended_id=False
        )
        self.bus.send(msg)

    def send(self, f):
        if not all(math.isfinite(v) for v in f):
            fail(f"refusing a non-finite force {list(f)}")
        data = protocol.encode(
            self.db, "FtWrench", {"Source": 1, "Fx": f[0], "Fy": f[1], "Fz": f[2]}, self.counter % 256
        )
        self.out(self.frame_id, data)
        if self.auth:
            self.follow()
            self.out(*self.auth.tag(self.frame_id, data))
        if self.counter == 0:  # what a script that starts this tool first can wait for
            print("push: sending", flush=True)
        self.counter += 1


def paced(rate_hz, duration_s):
    """Yields the time since start at rate_hz (absolute deadlines) until duration_s."""
    t0, k = time.monotonic(), 0
    while True:
        t = k / rate_hz
        if t > duration_s:
            return
        delay = t0 + t - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        yield t
        k += 1


def read_profile(path):
    """The rows t_s, fx_N, fy_N, fz_N after a header line; anything else is refused naming file and line."""
    try:
        text = textfile.read_text(path)
    except textfile.TextFileError as e:
        fail(str(e), 1)
    rows = []
    for i, row in enumerate(csv.reader(io.StringIO(text, newline="")), start=1):
        if i == 1:
            continue
        if len(row) < 4:
            fail(f"{path}:{i}: need t_s, fx_N, fy_N, fz_N", 1)
        try:
            vals = [float(v) for v in row[:4]]
        except ValueError:
            fail(f"{path}:{i}: not a number: {row[:4]}", 1)
        if not all(math.isfinite(v) for v in vals):
            fail(f"{path}:{i}: non-finite value", 1)
        if rows and vals[0] <= rows[-1][0]:
            fail(f"{path}:{i}: time must increase", 1)
        if not all(abs(f) <= MAX_FORCE_N for f in vals[1:]) or not 0.0 <= vals[0] <= MAX_DURATION_S:
            fail(
                f"{path}:{i}: need 0 <= t_s <= {MAX_DURATION_S:g} and |force| <= {MAX_FORCE_N:g} N per axis, got "
                f"{row[:4]}",
                1,
            )
        rows.append(vals)
    if not rows:
        fail(f"{path}: no samples", 1)
    return np.array(rows)


def operator(a, sender):
    """Paper 2's eq. 2 without feedforward: f_h = K_h (x_h - x) - K_hv (x' - x_h'), x from telemetry."""
    import lcm

    from varimp import telemetry_t  # the generated LCM types, installed with the tools (make)

    state = {"p": None}
    lc = lcm.LCM()
    lc.subscribe(
        "VARIMP_TELEMETRY", lambda ch, data: state.__setitem__("p", np.array(telemetry_t.decode(data).O_p_EE_m))
    )
    while state["p"] is None:
        if lc.handle_timeout(5000) <= 0:
            fail("no telemetry on VARIMP_TELEMETRY within 5 s (is varimp_ctrl running with LCM?)")
    start = state["p"].copy()
    R, w = a.size_m, 2 * math.pi / a.period_s
    prev, prev_t = start.copy(), 0.0
    for t in paced(a.rate_hz, a.duration_s):
        while lc.handle_timeout(0) > 0:
            pass
        s = w * t
        if a.target == "circle":
            xh, vh = (
                start + R * np.array([math.cos(s) - 1, math.sin(s), 0]),
                R * w * np.array([-math.sin(s), math.cos(s), 0]),
            )
        else:  # the "8"
            xh, vh = (
                start + R * np.array([math.sin(s), 0.5 * math.sin(2 * s), 0]),
                R * w * np.array([math.cos(s), math.cos(2 * s), 0]),
            )
        v = (state["p"] - prev) / max(t - prev_t, 1e-3)
        prev, prev_t = state["p"].copy(), t
        f = a.K_h * (xh - state["p"]) - a.K_hv * (v - vh)
        sender.send(np.clip(f, -a.max_force, a.max_force))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    ap.add_argument(
        "--can",
        metavar="URI",
        help="the bus, as the C programs take it: socketcan:IFACE or udpmc:GROUP:PORT (default: socketcan:vcan0)",
    )
    ap.add_argument(
        "--interface", choices=("socketcan", "udp_multicast"), help="older form of --can: python-can interface"
    )
    ap.add_argument("--channel", help="older form of --can: socketcan interface or udp_multicast group (default vcan0)")
    ap.add_argument("--port", type=int, help="older form of --can: udp_multicast port (default 43113)")
    ap.add_argument("--rate-hz", type=float, default=100.0, help="frames per second (default: %(default)s)")
    ap.add_argument(
        "--auth-key",
        metavar="FILE",
        help="authenticated frames (the plant's and the controller's --auth-key): each frame followed by its tag, "
        "sent once an authentic JointState brought the plant's session",
    )
    ap.add_argument(
        "--auth-wait-s", type=float, default=10.0, help="--auth-key: how long to wait for it (default: %(default)s)"
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("constant", help="a constant force")
    c.add_argument("--force", type=float, nargs=3, metavar=("FX", "FY", "FZ"), required=True, help="[N], base frame O")
    c.add_argument("--duration-s", type=float, default=2.0, help="how long (default: %(default)s)")
    p = sub.add_parser("csv", help="a force profile t_s, fx_N, fy_N, fz_N (linear in between)")
    p.add_argument("file")
    o = sub.add_parser("operator", help="a live operator (paper 2, eq. 2) reading the TCP from telemetry")
    o.add_argument("--target", choices=("circle", "eight"), default="circle")
    o.add_argument("--size-m", type=float, default=0.05, help='circle radius / "8" half-width (default: %(default)s)')
    o.add_argument("--period-s", type=float, default=8.0, help="(default: %(default)s)")
    o.add_argument("--duration-s", type=float, default=8.0, help="(default: %(default)s)")
    o.add_argument("--K-h", type=float, default=300.0, help="arm stiffness [N/m] (default: %(default)s)")
    o.add_argument("--K-hv", type=float, default=30.0, help="arm viscosity [Ns/m] (default: %(default)s)")
    o.add_argument("--max-force", type=float, default=40.0, help="per axis [N] (default: %(default)s)")
    a = ap.parse_args(argv)
    if not 1.0 <= a.rate_hz <= 1000.0:
        ap.error(f"--rate-hz must be in [1, 1000], got {a.rate_hz}")
    profile = read_profile(a.file) if a.cmd == "csv" else None
    if a.cmd == "constant" and (
        not 0 < a.duration_s <= MAX_DURATION_S or not all(abs(f) <= MAX_FORCE_N for f in a.force)
    ):
        ap.error(f"--duration-s in (0, {MAX_DURATION_S:g}] and |force| <= {MAX_FORCE_N:g} N per axis")
    if a.cmd == "operator" and not (
        0 < a.size_m <= 0.5 and 0.5 <= a.period_s <= 600 and 0 < a.duration_s <= 3600 and a.max_force > 0
    ):
        ap.error("operator: --size-m in (0, 0.5], --period-s in [0.5, 600], --duration-s in (0, 3600], --max-force > 0")
    auth = None
    if a.auth_key:
        try:
            auth = frame_auth.Auth(frame_auth.load_key(a.auth_key))
        except frame_auth.KeyFileError as e:
            fail(str(e))
    bus = open_bus(*bus_args(a, ap))  # only after every argument is checked
    sender = Sender(bus, auth)
    try:
        if auth:
            sender.wait_session(a.auth_wait_s)
        if a.cmd == "constant":
            for _ in paced(a.rate_hz, a.duration_s):
                sender.send(a.force)
        elif a.cmd == "csv":
            for t in paced(a.rate_hz, profile[-1, 0] - profile[0, 0]):
                sender.send([np.interp(profile[0, 0] + t, profile[:, 0], profile[:, i]) for i in (1, 2, 3)])
        else:
            operator(a, sender)
    finally:
        bus.shutdown()
    print(f"push: {sender.counter} FtWrench frames sent")
    return 0


if __name__ == "__main__":
    sys.exit(main())
