#!/usr/bin/env bash
# Plant benchmarks: plant-only steps per second (arm alone and the door scene, 1 ms steps) and lock-step round trips per second
# (varimp_plant + varimp_ctrl in damping mode, 10 s of simulated time, from the first answer on) over udp_multicast in a network namespace and over
# SocketCAN vcan0 (inside User-Mode Linux where the host has no CAN) and over the shared-memory bus (shm:NAME). Writes JSON to $1.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
out=$1
mkdir -p "$(dirname "$out")"
probe() { echo "bench 200000 $1 0 -0.3 0 -2.2 0 1.9 0.785" | "$top/build/tests/plant_probe" "$top/sim_plant/models/panda.urdf"; }
steps_per_s=$(probe 0)
door_steps_per_s=$(probe 1)
run() {  # backend URI -> round trips per second
    "$top/tests/run_isolated.sh" "$1" -- sh -c "
        $top/build/bin/varimp_plant --can $2 --lockstep --duration-s 10 > $top/build/bench-plant.json &
        p=\$!; sleep 0.3; $top/build/bin/varimp_ctrl --can $2 --lockstep --no-lcm --damping 5 --idle-exit-s 2 > /dev/null; wait \$p" >/dev/null
    python3 -c "import json; r = json.load(open('$top/build/bench-plant.json')); print(round((r['steps'] - 1) / r['running_wall_s'], 1))"
}
udpmc=$(run --netns udpmc)
socketcan=$(run --vcan socketcan:vcan0)
shm=$(run --netns "shm:bench-plant-$$")
rm -f "/dev/shm/varimp-can-bench-plant-$$"
rm -f "$top/build/bench-plant.json"
cat > "$out.tmp" <<JSON
{
  "benchmark": "plant",
  "plant_only_steps_per_s": $steps_per_s,
  "plant_only_realtime_factor_at_1kHz": $(python3 -c "print(round($steps_per_s / 1000, 1))"),
  "door_scene_steps_per_s": $door_steps_per_s,
  "door_scene_realtime_factor_at_1kHz": $(python3 -c "print(round($door_steps_per_s / 1000, 1))"),
  "lockstep_round_trips_per_s": {"udpmc_netns": $udpmc, "socketcan_vcan0": $socketcan, "shm": $shm},
  "target": "door scene >= 150,000 steps/s (150x real time at 1 kHz)"
}
JSON
mv "$out.tmp" "$out"
cat "$out"
