"""varimp-franka's cycles (franka_bridge.py is the program): the bus under python-can, what the summary counts,
and the three phases of a run around the robot link (robot_link.py): step 0 until a controller answers, torque
control, and braked cycles until a release."""

import sys
import time

import numpy as np

from varimp_tools import protocol
from varimp_tools.robot_link import BRAKED, FRAME_COMMAND, REPEAT_STATE, WAIT_OVER

FAULTS = protocol.values(protocol.load_dbc(), "PlantStatus", "Faults")  # the DBC's table, read once


def fault_names(link):
    return protocol.bit_names(FAULTS, link.faults())


def going_on(a, stop, k):
    """Step k is to run: no stop signal, and within --duration-s (0: no end)."""
    return not stop["now"] and (not a.steps or k <= a.steps)


def robot_errors(pf):
    """Every exception libfranka's bindings raise: FrankaException, and RuntimeError, the base of their Network-,
    Control-, Command-, Realtime- and InvalidOperationException and what a lost connection raises bare."""
    return (pf.FrankaException, RuntimeError)


def fail(msg, status=2):
    print(f"varimp-franka: {msg}", file=sys.stderr)
    raise SystemExit(status)


class Bus:
    """python-can under the C programs' --can URI: frames as (id, bytes, fd)."""

    def __init__(self, uri, tag=None):
        import can

        self.can, self.tag = can, tag  # tag: with --auth-key, the AuthTag of a frame (RobotLink.tag)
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
        if self.tag:
            tag_id, tag = self.tag(frame)
            self.bus.send(self.can.Message(arbitration_id=tag_id, data=tag, is_fd=True, is_extended_id=False))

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
        self.latency_us, self.cycle_us, self.events = [], [], []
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
        auth = dict(zip(("auth_refused", "unauth_stops"), link.auth_counts())) if link.authenticated else {}
        return {
            **auth,
            "cycles": self.cycles,
            "answered": self.answered,
            "missed": self.missed,
            "braked_cycles": self.braked_cycles,
            "last_answered_step": self.last_answered_step,
            "q_moved_max_rad": self.q_moved_rad,
            "latency_us": spread(self.latency_us),  # state out to its command in (the controller and the bus)
            "cycle_us": spread(self.cycle_us),  # readOnce returned to writeOnce returned (of libfranka's 1 ms)
            "faults": fault_names(link),
            "events": self.events,
        }


def spread(samples_us):
    x = np.array(samples_us) if samples_us else np.array([np.nan])
    return {"median": float(np.median(x)), "p99": float(np.percentile(x, 99)), "max": float(np.max(x))}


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
    while going_on(a, stop, k):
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
            stats.event(k, "braked: " + ", ".join(fault_names(link)) + "; motion stopped")
            return k + 1
        ctrl.writeOnce(t)
        stats.cycle_us.append((time.perf_counter() - t_sent) * 1e6)
        k += 1
    t = pf.Torques([0.0] * 7)
    t.motion_finished = True
    ctrl.writeOnce(t)
    return k


def braked(link, bus, robot, a, stats, k, stop, robot_faults):
    """The arm holds itself; the bus sees a braked plant (its state every cycle) until a release or the end."""
    while going_on(a, stop, k):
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
