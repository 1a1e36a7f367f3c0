#!/usr/bin/env bash
# Closed-loop benchmarks of varimp_ctrl with varimp_plant: lock-step control steps per second in door mode
# (Case 3: LQR gains, door task, tank, output chain; 10 s of simulated time) over udp_multicast in a network
# namespace, over SocketCAN vcan0 (inside User-Mode Linux where the host has no CAN) and over the shared-memory
# bus (shm:NAME, what make experiments uses; in a netns here only to reuse run()), that one with the plant on
# each engine (ODE, MuJoCo: shm_host, shm_host_mujoco); and 60 s in real
# time (hold mode, udp_multicast in a network namespace, both processes SCHED_FIFO): deadline misses,
# joint-state period jitter, and whether the plant's 3 ms watchdog ever braked. Writes JSON to $1.
#
# Steps per second are those of the running loop: from the first answered state to the end (the start, the
# controller's init and the plant's wait for its first answer, is reported apart as startup_s). A second
# run of each with --profile times every phase of a step in both processes (phase_us_per_step). Measured
# on this 2-core VM (2026-12-17; its speed varies by up to 2x from one minute to the next), udpmc in a
# netns, per step [us]:
#   plant: sense 1.7 | send (JointState + FtWrench, one sendmmsg) 16 | wait for the command 10-17 |
#          physics (gravity, friction, ODE step) 19-23 | ground truth 0 (off here)
#   ctrl:  accept (CRC, counter, supervisor) 1.5 | law 4.5 | send (TorqueCommand) 8.5 | telemetry 0 (off)
# Before: 119 us a step, of which about 40 us were two wake-ups (a receiver asleep in poll: the sender's
# sendto wakes it, through an IPI in this VM), 15 us reading our own multicast echoes, and one system call
# per frame; now a lock-step wait polls the socket for 200 us first (--spin-us, on more than one CPU), a
# kernel socket filter drops our own datagrams, and the frames of a step go out in one sendmmsg and come in
# with one recvmmsg. Over vcan0 in UML every system call (a clock read too) costs ~35 us: lock-step waits read
# no clock (vi_can_recv_within keeps the budget), 8 system calls a round trip instead of ~19 (door Case 3
# 850-1,220 -> 1,710-1,920 steps/s), and they sleep in the read itself (wait_in_read: one blocking recvmmsg,
# not select and then the read), 6 (2026-12-21, 9 interleaved A/B pairs: median 1,388 -> 1,775 steps/s);
# and the lock-step controller's clock is the plant's, timing 1 step in 10, 4 (2026-12-22, 5 alternating
# pairs: 4,455 -> 5,337 steps/s): the plant's send and read, the controller's read and send; what is left is
# those and two of UML's context switches.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
out=$1
mkdir -p "$(dirname "$out")"
tmp=$top/build/bench-closed-loop
mkdir -p "$tmp"
printf '[controller]\nmode = "door"\n[door]\ncase = 3\n' > "$tmp/door.toml"
printf '[controller]\nmode = "hold"\n' > "$tmp/hold.toml"
run() {  # isolation, URI, plant args, ctrl args, name
    "$top/tests/run_isolated.sh" "$1" -- sh -c "
        $top/build/bin/varimp_plant --can $2 $3 > $tmp/$5-plant.json &
        p=\$!; sleep 0.3; $top/build/bin/varimp_ctrl --can $2 --no-lcm $4 --idle-exit-s 2 > $tmp/$5-ctrl.json; wait \$p" >/dev/null
}
door_plant="--lockstep --scene $top/sim_plant/scenes/door.toml --duration-s 10"
door_ctrl="--lockstep --config $tmp/door.toml"
run --netns udpmc "$door_plant" "$door_ctrl" door-udpmc
run --netns udpmc "$door_plant --profile" "$door_ctrl --profile" door-udpmc-profile
run --vcan socketcan:vcan0 "$door_plant" "$door_ctrl" door-vcan
run --netns "shm:bench-$$" "$door_plant" "$door_ctrl" door-shm
run --netns "shm:bench-$$" "$door_plant --profile" "$door_ctrl --profile" door-shm-profile
# the same on the plant's MuJoCo engine, in this run beside ODE's
run --netns "shm:bench-$$" "$door_plant --engine mujoco" "$door_ctrl" door-shm-mujoco
run --netns "shm:bench-$$" "$door_plant --engine mujoco --profile" "$door_ctrl --profile" door-shm-mujoco-profile
rm -f "/dev/shm/varimp-can-bench-$$"
run --vcan socketcan:vcan0 "$door_plant --profile" "$door_ctrl --profile" door-vcan-profile
# real time with both processes SCHED_FIFO (plant 80, controller 90) and memory locked
run --netns udpmc "--duration-s 60 --rt 80" "--config $tmp/hold.toml --rt 90" rt-udpmc
python3 - "$tmp" "$out" <<'PY'
import json, os, sys
tmp, out = sys.argv[1], sys.argv[2]
load = lambda n: json.load(open(os.path.join(tmp, n)))
res = {"benchmark": "closed_loop", "lockstep_door_case3_steps_per_s": {}, "lockstep_startup_s": {},
       "lockstep_phase_us_per_step": {}, "targets": {"udpmc_netns": 20000, "socketcan_vcan0": 3000}}
for name, key in (("door-udpmc", "udpmc_netns"), ("door-vcan", "socketcan_vcan0"), ("door-shm", "shm_host"),
                  ("door-shm-mujoco", "shm_host_mujoco")):
    p, c = load(name + "-plant.json"), load(name + "-ctrl.json")
    assert c["answered"] == p["steps"] == p["commands"], (name, c["answered"], p["steps"], p["commands"])
    res["lockstep_door_case3_steps_per_s"][key] = round((p["steps"] - 1) / p["running_wall_s"], 1)
    res["lockstep_startup_s"][key] = p["startup_s"]
    res.setdefault("lockstep_door_phase_reached", {})[key] = c["door_phase"]
    pp, cp = load(name + "-profile-plant.json"), load(name + "-profile-ctrl.json")
    res["lockstep_phase_us_per_step"][key] = {"plant": pp["phase_us_per_step"], "ctrl": cp["phase_us_per_step"],
                                              "steps_per_s_while_profiled": round((pp["steps"] - 1) / pp["running_wall_s"], 1)}
steps = res["lockstep_door_case3_steps_per_s"]
res["shm_mujoco_over_ode"] = round(steps["shm_host_mujoco"] / steps["shm_host"], 2)
p, c = load("rt-udpmc-plant.json"), load("rt-udpmc-ctrl.json")
res["realtime_60s_hold_udpmc"] = {
    "steps": p["steps"], "wall_s": p["wall_s"], "deadline_us": 500, "deadline_misses": c["overruns"],
    "worst_step_us": c["worst_step_us"], "state_period_mean_us": c["state_period_mean_us"],
    "state_period_std_us": c["state_period_std_us"], "state_period_max_us": c["state_period_max_us"],
    "states_later_than_1p5ms": c["states_late_1p5ms"], "plant_watchdog_brake_step": p["brake_step"]}
with open(out + ".tmp", "w") as f:
    json.dump(res, f, indent=2)
os.replace(out + ".tmp", out)
print(json.dumps(res, indent=2))
PY
