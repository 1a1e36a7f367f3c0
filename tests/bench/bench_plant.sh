#!/usr/bin/env bash
# Plant benchmarks: plant-only steps per second (arm alone and the door scene, 1 ms steps) on both engines, ODE and
# MuJoCo, side by side in this run (alternating, three of each, the median), and lock-step round trips per second
# (varimp_plant + varimp_ctrl in damping mode, 10 s of simulated time, from the first answer on) over udp_multicast in
# a network namespace, over SocketCAN vcan0 (inside User-Mode Linux where the host has no CAN) and over the
# shared-memory bus (shm:NAME), that one on both engines. Writes JSON to $1.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
out=$1
mkdir -p "$(dirname "$out")"
probe() {  # engine, door (0/1) -> steps per second (the probe's second number says whether the engine diverged)
    local r
    r=$(printf 'engine %s\nbench 200000 %s 0 -0.3 0 -2.2 0 1.9 0.785\n' "$1" "$2" | "$top/build/tests/plant_probe" "$top/sim_plant/models/panda.urdf" | tail -1)
    [ "${r#* }" = 0 ] || { echo "bench_plant: the $1 engine diverged (scene door=$2)" >&2; exit 1; }
    echo "${r% *}"
}
median3() { printf '%s\n' "$@" | sort -g | sed -n 2p; }
declare -A sps
for scene in 0 1; do
    a=() b=()
    for _ in 1 2 3; do a+=("$(probe ode $scene)"); b+=("$(probe mujoco $scene)"); done
    sps[ode$scene]=$(median3 "${a[@]}")
    sps[mujoco$scene]=$(median3 "${b[@]}")
done
run() {  # isolation, backend URI[, engine] -> round trips per second
    "$top/tests/run_isolated.sh" "$1" -- sh -c "
        $top/build/bin/varimp_plant --can $2 --lockstep --duration-s 10 --engine ${3:-ode} > $top/build/bench-plant.json &
        p=\$!; sleep 0.3; $top/build/bin/varimp_ctrl --can $2 --lockstep --no-lcm --damping 5 --idle-exit-s 2 > /dev/null; wait \$p" >/dev/null
    python3 -c "import json; r = json.load(open('$top/build/bench-plant.json')); print(round((r['steps'] - 1) / r['running_wall_s'], 1))"
}
udpmc=$(run --netns udpmc)
socketcan=$(run --vcan socketcan:vcan0)
shm=$(run --netns "shm:bench-plant-$$")
shm_mujoco=$(run --netns "shm:bench-plant-$$" mujoco)
rm -f "/dev/shm/varimp-can-bench-plant-$$"
rm -f "$top/build/bench-plant.json"
ratio() { python3 -c "print(round($1 / $2, 2))"; }
cat > "$out.tmp" <<JSON
{
  "benchmark": "plant",
  "plant_only_steps_per_s": {"ode": ${sps[ode0]}, "mujoco": ${sps[mujoco0]}},
  "door_scene_steps_per_s": {"ode": ${sps[ode1]}, "mujoco": ${sps[mujoco1]}},
  "mujoco_over_ode": {"plant_only": $(ratio ${sps[mujoco0]} ${sps[ode0]}), "door_scene": $(ratio ${sps[mujoco1]} ${sps[ode1]})},
  "door_scene_realtime_factor_at_1kHz": {"ode": $(python3 -c "print(round(${sps[ode1]} / 1000, 1))"), "mujoco": $(python3 -c "print(round(${sps[mujoco1]} / 1000, 1))")},
  "lockstep_round_trips_per_s": {"udpmc_netns": $udpmc, "socketcan_vcan0": $socketcan, "shm": $shm, "shm_mujoco": $shm_mujoco},
  "method": "plant-only: the plant's body (sense, gravity compensation, scene wrenches, engine step) under a joint PD about the start with joint 1 swung, 200,000 steps, ODE and MuJoCo alternating three times each in this run, the median of each",
  "targets": {"door_scene_mujoco_over_ode": 2.0, "door_scene_steps_per_s": 150000}
}
JSON
mv "$out.tmp" "$out"
cat "$out"
