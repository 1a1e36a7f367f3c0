#!/usr/bin/env bash
# Run a command inside User-Mode Linux with a real SocketCAN vcan0 (mtu 72, CAN FD) and a multicast route
# on the guest's own loopback, and exit with the command's exit status.
#
# The guest sees the host's root file system read-only through hostfs, with the work tree (the current
# git top level, or VARIMP_UML_TREE) mounted read-write, so host-built binaries and the project venv run
# unchanged. /tmp inside the guest is the guest's own tmpfs. stdout and stderr of the command arrive merged
# on stdout. Needs Debian's user-mode-linux package; the ptrace shim (see ptrace_xstate_shim.c) is built
# by the Makefile into build/uml/.
set -euo pipefail

usage() {
    cat <<USAGE
usage: $0 [--mem MIB] [--] COMMAND [ARG...]
  Runs COMMAND in the current directory inside User-Mode Linux with vcan0 up; exits with its status.
  --mem MIB   guest memory in MiB (default 1024)
  env VARIMP_UML_TREE   directory mounted read-write in the guest (default: git top level of \$PWD)
USAGE
}

mem_mib=1024
while [ $# -gt 0 ]; do
    case "$1" in
        -h|--help) usage; exit 0 ;;
        --mem) mem_mib="$2"; shift 2 ;;
        --) shift; break ;;
        -*) echo "run_in_uml: unknown option '$1'" >&2; usage >&2; exit 2 ;;
        *) break ;;
    esac
done
[ $# -gt 0 ] || { usage >&2; exit 2; }

here=$(cd "$(dirname "$0")" && pwd)
tree=${VARIMP_UML_TREE:-$(git -C "$PWD" rev-parse --show-toplevel 2>/dev/null || pwd)}
tree=$(cd "$tree" && pwd)
case "$PWD/" in "$tree"/*) ;; *) echo "run_in_uml: \$PWD ($PWD) is outside the tree $tree mounted in the guest" >&2; exit 2 ;; esac
case "$tree" in *[[:space:]]*) echo "run_in_uml: the tree path '$tree' holds whitespace; the guest kernel command line cannot carry it" >&2; exit 2 ;; esac

uml=$(command -v linux.uml || true)
[ -n "$uml" ] || { echo "run_in_uml: linux.uml not found (apt-get install user-mode-linux)" >&2; exit 2; }
shim="$tree/build/uml/ptrace_xstate_shim.so"
[ -f "$shim" ] || { echo "run_in_uml: $shim missing (run make)" >&2; exit 2; }
moddir=$(ls -d /usr/lib/uml/modules/*/ 2>/dev/null | head -n 1)
[ -n "$moddir" ] || { echo "run_in_uml: no UML modules under /usr/lib/uml/modules" >&2; exit 2; }
kver=$(basename "$moddir")

mkdir -p "$tree/build/uml/jobs"
job=$(mktemp -d "$tree/build/uml/jobs/job.XXXXXX")
trap 'rm -rf "$job"' EXIT
mkdir -p "$job/modroot/lib/modules" "$job/umldir"
ln -s "$moddir" "$job/modroot/lib/modules/$kver"
{
    printf 'export VARIMP_IN_UML=1\n'
    printf 'export HOME=/tmp\n'
    for v in PATH VIRTUAL_ENV PYTHONPATH LD_LIBRARY_PATH LCM_DEFAULT_URL VARIMP_ISOLATION VARIMP_BIN_DIR VARIMP_TESTBIN_DIR ASAN_OPTIONS UBSAN_OPTIONS; do
        [ -n "${!v:-}" ] && printf 'export %s=%q\n' "$v" "${!v}"
    done
} > "$job/env.sh"
{
    printf 'cd %q || exit 126\n' "$PWD"
    printf 'exec'; printf ' %q' "$@"; printf ' 2>&1\n'
} > "$job/cmd.sh"

# The guest kernel prints a few lines at boot and power-off even with `quiet`; they are not the command's.
boot_noise='^(SELinux: |mmapper_init - find_iomem failed|Failed to initialize ubd device|sysrq: Power Off|reboot: Power down)'
set +e
LD_PRELOAD="$shim" "$uml" mem="${mem_mib}M" root=/dev/root rootfstype=hostfs rootflags=/ ro \
    init="$here/guest_init.sh" uml_dir="$job/umldir" con=null con0=null,fd:1 quiet \
    VARIMP_UML_TREE="$tree" VARIMP_UML_JOB="$job" </dev/null | { grep --line-buffered -vE "$boot_noise" || true; }
rc=${PIPESTATUS[0]}
set -e
exit $rc
