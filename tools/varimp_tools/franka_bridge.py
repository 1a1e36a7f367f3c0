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

from varimp_tools import add_version, panda, strict_json
from varimp_tools.franka_cycles import Bus, Stats, braked, controlled, fail, first_answer, going_on, robot_errors
from varimp_tools.robot_link import LinkError, RobotLink


def run(a, stop):
    import pylibfranka as pf

    arm = panda.ARMS[a.arm]
    try:
        link = RobotLink(
            arm["tau_max_Nm"],
            arm["tau_rate_max_Nm_s"],
            panda.CONTROL_PERIOD_S,
            a.watchdog_ms * 1e-3,
            a.budget_us * 1e-6,
            a.startup_wait_s,
        )
        if a.auth_key:
            link.authenticate(a.auth_key)
    except LinkError as e:
        fail(str(e), 2 if a.auth_key and "--auth-key" in str(e) else 1)
    bus, stats = Bus(a.can, link.tag if a.auth_key else None), Stats()
    try:
        robot = pf.Robot(a.robot, pf.RealtimeConfig.kEnforce if a.realtime == "enforce" else pf.RealtimeConfig.kIgnore)
    except robot_errors(pf) as e:
        bus.close()
        fail(f"--robot {a.robot}: {e}", 1)
    if not first_answer(link, bus, robot, stats):
        bus.close()
        fail(f"no controller answered the first state within {a.startup_wait_s:g} s", 1)
    k, robot_faults, lost = 1, 0, False
    while going_on(a, stop, k):
        try:
            k = controlled(link, bus, robot, a, stats, k, stop)
        except robot_errors(pf) as e:  # a reflex, a communication violation: the robot stopped itself
            robot_faults = link.robot_error_bit
            stats.event(k, f"robot error: {e}")
            bus.send(link.status_frame(k, robot_faults))
        try:
            k = braked(link, bus, robot, a, stats, k, stop, robot_faults)
        except robot_errors(pf) as e:  # the robot is gone: no state to send, nothing to command
            stats.event(k, f"robot lost: {e}")
            bus.send(link.status_frame(k, link.robot_error_bit))
            lost = True
            break
    bus.close()
    return stats.summary(link), lost


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_version(ap)
    ap.add_argument("--robot", required=True, metavar="HOST", help="the arm's FCI address (a simulator: 127.0.0.1)")
    ap.add_argument("--can", required=True, metavar="URI", help="the bus: socketcan:IFACE or udpmc:GROUP:PORT[:TTL]")
    ap.add_argument(
        "--arm",
        choices=panda.ARM_NAMES,
        default="fr3",
        help="the arm: its torque and torque-rate limits bound a command (default fr3; declared/<arm>.toml)",
    )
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
    ap.add_argument(
        "--auth-key",
        metavar="FILE",
        help="authenticated frames, as varimp_plant --auth-key: the bridge draws the session, sends each frame "
        "with its tag and takes a command only by its tag",
    )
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
    summary, lost = run(a, stop)
    print(strict_json.dumps(summary, indent=1))
    if a.summary:
        strict_json.write(a.summary, summary)
    if lost:
        fail("the robot was lost (see the events above)", 1)


if __name__ == "__main__":
    main()
