"""varimp-franka: a Franka arm on the varimp bus, the plant's twin. Each libfranka torque-control cycle sends
the arm's JointState (q, dq, tau_J, the cycle's step k) on the bus, waits at most --budget-us for the
TorqueCommand that answers step k and hands it to libfranka as franka::Torques (without gravity: the arm
compensates its own). Between the bus and the arm stands the plant's own node and guard (robot_link: torque and
rate limits, watchdog, EmergencyStop and release): a missed answer ramps the torque from the last accepted
command toward zero at the arm's 1000 Nm/s rate limit; after --watchdog-ms without one, or on an EmergencyStop,
the motion is stopped (the arm holds itself) and the bus sees a braked plant until an EmergencyStop with
Active = 0 releases it. libfranka's errors (reflexes, communication violations) latch ROBOT_ERROR in
PlantStatus, with the error's text in the log and the summary.

    varimp-franka --robot 172.16.0.2 --can socketcan:can0
    varimp-franka --robot 127.0.0.1 --can udpmc:239.74.163.2:43113:0 --realtime ignore --duration-s 10

The robot side is pylibfranka (libfranka's own bindings); a simulator that speaks the robot's protocol on
127.0.0.1 (franky-sim) stands in for an arm in the tests (make franka-sim-test)."""

import argparse
import os
import signal
import sys
import time

import numpy as np

from varimp_tools import add_version, panda, protocol, strict_json
from varimp_tools.robot_link import BRAKED, FRAME_COMMAND, REPEAT_STATE, WAIT_OVER, LinkError, RobotLink


def fail(msg, status=2):
    print(f"varimp-franka: {msg}", file=sys.stderr)
    raise SystemExit(status)


class Bus:
    """python-can under the C programs' --can URI: frames as (id, bytes, fd)."""

    def __init__(self, uri):
        import can

        self.can = can
        try:
            interface, channel, port, ttl = protocol.parse_can_uri(uri)
        except ValueError as e:
            fail(str(e))
        try:
            if interface == "socketcan":
                self.bus = can.Bus(interface="socketcan", channel=channel, fd=True)
            else:
                self.bus = can.Bus(interface="udp_multicast", channel=channel, port=port, hop_limit=ttl, fd=True)
        except (OSError, can.CanError) as e:
            fail(f"cannot open --can {uri}: {e}", 1)

    def send(self, frame):
        frame_id, data = frame  # the arm's frames: JointState, PlantStatus, FtWrench, all CAN FD
        self.bus.send(self.can.Message(arbitration_id=frame_id, data=data, is_fd=True, is_extended_id=False))

    def recv(self, timeout_s):
        m = self.bus.recv(max(0.0, timeout_s))
        return None if m is None else (m.arbitration_id, bytes(m.data), m.is_fd)

    def close(self):
        self.bus.shutdown()


class Stats:
    """What the summary reports: cycles, answers, the bus latency (state out to command in) and the stops."""

    def __init__(self):
        self.cycles = self.answered = self.missed = self.braked_cycles = 0
        self.last_answered_step = -1
        self.latency_us, self.events = [], []
        self.q_first_rad, self.q_moved_rad = None, 0.0  # the joints' largest excursion from the first state

    def state(self, q_rad):
        q = np.asarray(q_rad)
        if self.q_first_rad is None:
            self.q_first_rad = q.copy()
        self.q_moved_rad = max(self.q_moved_rad, float(np.max(np.abs(q - self.q_first_rad))))

    def event(self, k, what):
        print(f"varimp-franka: step {k}: {what}", file=sys.stderr, flush=True)
        self.events.append({"step": k, "what": what})

    def summary(self, link):
        lat = np.array(self.latency_us) if self.latency_us else np.array([np.nan])
        return {
            "cycles": self.cycles,
            "answered": self.answered,
            "missed": self.missed,
            "braked_cycles": self.braked_cycles,
            "last_answered_step": self.last_answered_step,
            "q_moved_max_rad": self.q_moved_rad,
            "latency_us": {
                "median": float(np.median(lat)),
                "p99": float(np.percentile(lat, 99)),
                "max": float(np.max(lat)),
            },
            "faults": protocol.bit_names(protocol.values(protocol.load_dbc(), "PlantStatus", "Faults"), link.faults()),
            "events": self.events,
        }


def wait_answer(link, bus, k, t_sent, stats):
    """Frames until step k's wait is over (its command, or the budget gone): True if the command was accepted."""
    deadline = t_sent + link.slice_s(float("nan"))
    over = False
    while not over:
        frame = bus.recv(deadline - time.perf_counter())
        if frame is None:
            link.on_silence(float("nan"))
            break
        what, over = link.on_frame(*frame)
        if what == FRAME_COMMAND and link.answered(k):
            stats.latency_us.append((time.perf_counter() - t_sent) * 1e6)
    link.end(float("nan"))
    return link.answered(k)


def first_answer(link, bus, robot, stats):
    """Step 0, before the arm is under torque control: its state, sent again every 10 ms until a controller
    answers (the plant's start rule). False when none did within --startup-wait-s."""
    s = robot.read_once()
    frame = link.state_frame(0, s.q, s.dq, s.tau_J)
    link.begin(0, time.monotonic())
    bus.send(frame)
    bus.send(link.status_frame(0))
    over = False
    while not over:
        got = bus.recv(link.slice_s(time.monotonic()))
        if got is not None:
            over = link.on_frame(*got)[1]
            continue
        what = link.on_silence(time.monotonic())
        if what & REPEAT_STATE:
            bus.send(link.state_frame(0, s.q, s.dq, s.tau_J))
        over = bool(what & WAIT_OVER)
    return link.end(time.monotonic())


def controlled(link, bus, robot, a, stats, k, stop):
    """Torque control from step k until a brake, an error, --duration-s or a stop signal: the next step."""
    import pylibfranka as pf

    ctrl = robot.start_torque_control()
    last = a.steps if a.steps else None
    while not stop["now"] and (last is None or k <= last):
        s, _ = ctrl.readOnce()
        t_sent = time.perf_counter()
        link.begin(k, float("nan"))
        bus.send(link.state_frame(k, s.q, s.dq, s.tau_J))
        if k % 10 == 0:
            bus.send(link.status_frame(k))
        if a.wrench_from_robot:
            bus.send(link.wrench_frame(s.O_F_ext_hat_K))
        stats.cycles += 1
        stats.state(s.q)
        if wait_answer(link, bus, k, t_sent, stats):
            stats.answered += 1
            stats.last_answered_step = k
        else:
            stats.missed += 1
        tau, braked = link.torque()
        t = pf.Torques(tau)
        if braked:
            t.motion_finished = True
            ctrl.writeOnce(t)
            stats.event(
                k, "braked: " + ", ".join(protocol.bit_names(faults_table(), link.faults())) + "; motion stopped"
            )
            return k + 1
        ctrl.writeOnce(t)
        k += 1
    t = pf.Torques([0.0] * 7)
    t.motion_finished = True
    ctrl.writeOnce(t)
    return k


def faults_table():
    return protocol.values(protocol.load_dbc(), "PlantStatus", "Faults")


def braked(link, bus, robot, a, stats, k, stop, robot_faults):
    """The arm holds itself; the bus sees a braked plant (its state every cycle) until a release or the end."""
    last = a.steps if a.steps else None
    while not stop["now"] and (last is None or k <= last):
        s = robot.read_once()
        stats.state(s.q)
        kind = link.begin(k, time.monotonic())
        bus.send(link.state_frame(k, s.q, s.dq, s.tau_J))
        if k % 10 == 0:
            bus.send(link.status_frame(k, robot_faults))
        t0 = time.perf_counter()
        while (got := bus.recv(0.001 - (time.perf_counter() - t0))) is not None:
            link.on_frame(*got)
        link.on_silence(time.monotonic())
        link.end(time.monotonic())
        stats.braked_cycles += 1
        k += 1
        if kind == BRAKED and not link.torque()[1] and not robot_faults:
            stats.event(k, "released: torque control again")
            return k
    return k


def run(a, stop):
    import pylibfranka as pf

    try:
        link = RobotLink(
            panda.TAU_MAX_NM,
            panda.TAU_RATE_MAX_NM_S,
            panda.CONTROL_PERIOD_S,
            a.watchdog_ms * 1e-3,
            a.budget_us * 1e-6,
            a.startup_wait_s,
        )
    except LinkError as e:
        fail(str(e), 1)
    bus, stats = Bus(a.can), Stats()
    try:
        robot = pf.Robot(a.robot, pf.RealtimeConfig.kEnforce if a.realtime == "enforce" else pf.RealtimeConfig.kIgnore)
    except pf.FrankaException as e:
        fail(f"--robot {a.robot}: {e}", 1)
    if not first_answer(link, bus, robot, stats):
        fail(f"no controller answered the first state within {a.startup_wait_s:g} s", 1)
    k, robot_faults = 1, 0
    while not stop["now"] and (not a.steps or k <= a.steps):
        try:
            k = controlled(link, bus, robot, a, stats, k, stop)
        except pf.FrankaException as e:  # a reflex, a communication violation: the robot stopped itself
            robot_faults = link.robot_error_bit
            stats.event(k, f"robot error: {e}")
            bus.send(link.status_frame(k, robot_faults))
        k = braked(link, bus, robot, a, stats, k, stop, robot_faults)
    bus.close()
    return stats.summary(link)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    ap.add_argument("--robot", required=True, metavar="HOST", help="the arm's FCI address (a simulator: 127.0.0.1)")
    ap.add_argument("--can", required=True, metavar="URI", help="the bus: socketcan:IFACE or udpmc:GROUP:PORT[:TTL]")
    ap.add_argument(
        "--realtime",
        choices=("enforce", "ignore"),
        default="enforce",
        help="libfranka's real-time check: enforce (a real-time kernel; the default) or ignore (a simulator)",
    )
    ap.add_argument(
        "--budget-us", type=float, default=600.0, help="how long a cycle waits for its command [us] (default 600)"
    )
    ap.add_argument(
        "--watchdog-ms", type=float, default=3.0, help="no accepted command this long stops the motion [ms] (default 3)"
    )
    ap.add_argument(
        "--startup-wait-s",
        type=float,
        default=30.0,
        help="wait for a controller to answer the first state [s] (default 30)",
    )
    ap.add_argument(
        "--duration-s", type=float, default=0.0, help="stop after this long [s] (default 0: until SIGINT or SIGTERM)"
    )
    ap.add_argument(
        "--wrench-from-robot",
        action="store_true",
        help="send the robot's external-wrench estimate (O_F_ext_hat_K) as FtWrench, source ROBOT_ESTIMATE",
    )
    ap.add_argument(
        "--rt",
        type=int,
        metavar="PRIO",
        help="run SCHED_FIFO at this priority (1-99; root or CAP_SYS_NICE), as varimp_ctrl --rt",
    )
    ap.add_argument("--summary", metavar="FILE", help="write the run's summary (cycles, answers, latency) as JSON")
    a = ap.parse_args(argv)
    if not (0 < a.budget_us < 1000 and 1 <= a.watchdog_ms <= 1000 and a.startup_wait_s > 0 and a.duration_s >= 0):
        fail("need 0 < --budget-us < 1000, 1 <= --watchdog-ms <= 1000, --startup-wait-s > 0, --duration-s >= 0")
    a.steps = round(a.duration_s / panda.CONTROL_PERIOD_S)
    if a.rt is not None:
        if not 1 <= a.rt <= 99:
            fail("--rt: a priority 1-99")
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(a.rt))
        except OSError as e:
            fail(f"--rt {a.rt}: cannot run SCHED_FIFO ({e})", 1)
    stop = {"now": False}
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.__setitem__("now", True))
    summary = run(a, stop)
    print(strict_json.dumps(summary, indent=1))
    if a.summary:
        strict_json.write(a.summary, summary)


if __name__ == "__main__":
    main()
