#!/usr/bin/env bash
# Closed-loop benchmarks of varimp_ctrl with varimp_plant: lock-step control steps per second in door mode
# (Case 3: LQR gains, door task, tank, output chain; 10 s of simulated time) over udp_multicast in a network
# namespace and over SocketCAN vcan0 (inside User-Mode Linux where the host has no CAN); and 60 s in real
# time (hold mode, udp_multicast in a network namespace, both processes SCHED_FIFO): deadline misses, joint-state period jitter, and
# whether the plant's 3 ms watchdog ever braked. Writes JSON to $1.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
out=$1
tmp=$top/build/bench-closed-loop
mkdir -p "$tmp"
printf '[controller]\nmode = "door"\n[door]\ncase = 3\n' > "$tmp/door.toml"
printf '[controller]\nmode = "hold"\n' > "$tmp/hold.toml"
run() {  # isolation, URI, plant args, ctrl args, name
    "$top/tests/run_isolated.sh" "$1" -- sh -c "
        $top/build/bin/varimp_plant --can $2 $3 > $tmp/$5-plant.json &
        p=\$!; sleep 0.3; $top/build/bin/varimp_ctrl --can $2 --no-lcm $4 --idle-exit-s 2 > $tmp/$5-ctrl.json; wait \$p" >/dev/null
}
run --netns udpmc "--lockstep --scene $top/sim_plant/scenes/door.toml --duration-s 10" "--lockstep --config $tmp/door.toml" door-udpmc
run --vcan socketcan:vcan0 "--lockstep --scene $top/sim_plant/scenes/door.toml --duration-s 10" "--lockstep --config $tmp/door.toml" door-vcan
# real time with both processes SCHED_FIFO (plant 80, controller 90) and memory locked
run --netns udpmc "--duration-s 60 --rt 80" "--config $tmp/hold.toml --rt 90" rt-udpmc
python3 - "$tmp" "$out" <<'PY'
import json, os, sys
tmp, out = sys.argv[1], sys.argv[2]
load = lambda n: json.load(open(os.path.join(tmp, n)))
res = {"benchmark": "closed_loop", "lockstep_door_case3_steps_per_s": {}}
for name, key in (("door-udpmc", "udpmc_netns"), ("door-vcan", "socketcan_vcan0")):
    p, c = load(name + "-plant.json"), load(name + "-ctrl.json")
    res["lockstep_door_case3_steps_per_s"][key] = round(c["answered"] / p["wall_s"], 1)
    res.setdefault("lockstep_door_phase_reached", {})[key] = c["door_phase"]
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
