#!/usr/bin/env bash
# Run a command where multicast and CAN traffic cannot leave the test: never in this machine's own
# network namespace.
#
#   run_isolated.sh --netns -- CMD...   in a fresh network namespace (loopback up, 224.0.0.0/4 on lo),
#                                       removed afterwards
#   run_isolated.sh --vcan  -- CMD...   as --netns plus a real SocketCAN vcan0 (mtu 72, CAN FD) inside
#                                       it, where the host kernel has vcan; otherwise inside User-Mode
#                                       Linux (tests/uml/run_in_uml.sh), which brings the same setup
# Exits with CMD's status. VARIMP_ISOLATION=netns|uml is exported to CMD.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

usage() { sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; }
mode=""
while [ $# -gt 0 ]; do
    case "$1" in
        --netns|--vcan) mode=${1#--}; shift ;;
        -h|--help) usage; exit 0 ;;
        --) shift; break ;;
        *) break ;;
    esac
done
[ -n "$mode" ] && [ $# -gt 0 ] || { usage >&2; exit 2; }

ns="varimp-test-$$"
cleanup() { ip netns del "$ns" 2>/dev/null || true; }
if ! ip netns add "$ns" 2>/dev/null; then
    if [ "$mode" = vcan ]; then
        exec env VARIMP_ISOLATION=uml "$here/uml/run_in_uml.sh" "$@"
    fi
    echo "run_isolated: cannot create a network namespace (need root and iproute2)" >&2
    exit 2
fi
trap cleanup EXIT
ip -n "$ns" link set lo up
ip -n "$ns" route add 224.0.0.0/4 dev lo
if [ "$mode" = vcan ]; then
    if ! { modprobe -q vcan 2>/dev/null; ip -n "$ns" link add dev vcan0 type vcan 2>/dev/null; }; then
        cleanup
        trap - EXIT
        exec env VARIMP_ISOLATION=uml "$here/uml/run_in_uml.sh" "$@"
    fi
    ip -n "$ns" link set vcan0 mtu 72
    ip -n "$ns" link set vcan0 up
fi
set +e
ip netns exec "$ns" env VARIMP_ISOLATION=netns "$@"
rc=$?
set -e
exit $rc
