#!/bin/bash
# make valgrind: a 10 s lock-step closed loop (paper 2's field, the adaptive law; udp_multicast CAN, in a
# network namespace made for it) with varimp_plant and varimp_ctrl each under valgrind memcheck, every leak
# kind an error. Passes when both exit 0 (valgrind's --error-exitcode is 99), the plant ran 10,000 steps and
# the controller answered them. Logs: out/valgrind/{plant,ctrl}.log.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "${VARIMP_ISOLATION:-}" != netns ]; then
  exec tests/run_isolated.sh --netns -- "$0" "$@"
fi
command -v valgrind >/dev/null || { echo "make valgrind: valgrind not found (apt-get install valgrind)" >&2; exit 2; }
mkdir -p out/valgrind
VG=(valgrind --tool=memcheck --error-exitcode=99 --leak-check=full --show-leak-kinds=all
    --errors-for-leak-kinds=definite,indirect,possible --track-origins=yes --num-callers=30)
url="udpmc:239.74.163.9:43199"
LCM_DEFAULT_URL="file://$PWD/out/valgrind/telemetry.lcmlog?mode=w" "${VG[@]}" --log-file=out/valgrind/plant.log \
  build/bin/varimp_plant --can "$url" --lockstep --scene sim_plant/scenes/field_linear.toml --duration-s 10 \
  > out/valgrind/plant.json &
plant=$!
sleep 3  # valgrind's start-up before the plant's first state
LCM_DEFAULT_URL="file://$PWD/out/valgrind/telemetry.lcmlog?mode=w" "${VG[@]}" --log-file=out/valgrind/ctrl.log \
  build/bin/varimp_ctrl --can "$url" --lockstep --config firmware/app/configs/paper2/field_nonrep_adaptive.toml --idle-exit-s 20 \
  > out/valgrind/ctrl.json &
ctrl=$!
rc_p=0; rc_c=0
wait $plant || rc_p=$?
wait $ctrl || rc_c=$?
rm -f out/valgrind/telemetry.lcmlog
for who in plant ctrl; do
  grep -E "ERROR SUMMARY|definitely lost|indirectly lost|possibly lost|still reachable" out/valgrind/$who.log | sed "s/^/$who: /"
done
steps=$(grep -o '"steps": *[0-9]*' out/valgrind/plant.json | grep -o '[0-9]*$' || echo 0)
answered=$(grep -o '"answered": *[0-9]*' out/valgrind/ctrl.json | grep -o '[0-9]*$' || echo 0)
echo "valgrind: plant exit $rc_p ($steps steps), controller exit $rc_c ($answered answered)"
[ "$rc_p" = 0 ] && [ "$rc_c" = 0 ] && [ "${steps:-0}" -ge 10000 ] && [ "${answered:-0}" -ge 9990 ]
