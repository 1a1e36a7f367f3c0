#!/usr/bin/env bash
# Install what varimp needs, idempotently and quietly: the Debian packages below and the project venv
# (.venv, pinned by tools/requirements.txt). A second run finds everything present and does nothing.
# Output of the installers goes to build/deps.log; on failure its tail is shown.
set -euo pipefail

top=$(cd "$(dirname "$0")/.." && pwd)
log="$top/build/deps.log"
mkdir -p "$top/build"

debian_packages=(
    build-essential cmake pkg-config python3-venv
    libeigen3-dev libode-dev liburdfdom-dev liburdfdom-headers-dev libcmocka-dev libglib2.0-dev libtomlplusplus-dev
    can-utils user-mode-linux kmod iproute2 valgrind universal-ctags openjdk-17-jdk-headless xz-utils clang-format
    gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-dev qemu-system-arm
)

fail() { echo "install-deps: $1 (see $log)" >&2; tail -n 20 "$log" >&2 || true; exit 1; }

missing=()
for p in "${debian_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
    echo "install-deps: installing Debian packages: ${missing[*]}"
    sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
    { $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"; } \
        >>"$log" 2>&1 || fail "apt-get install failed"
fi

req="$top/tools/requirements.txt"
venv="$top/.venv"
want=$(sha256sum "$req" | cut -d' ' -f1)
have=$(cat "$venv/.requirements.sha256" 2>/dev/null || true)
if [ "$want" != "$have" ] || [ ! -x "$venv/bin/python" ]; then
    echo "install-deps: creating the Python venv in .venv from tools/requirements.txt"
    python=${VARIMP_PYTHON:-python3}
    [ -x "$venv/bin/python" ] || "$python" -m venv "$venv" >>"$log" 2>&1 || fail "python3 -m venv failed"
    "$venv/bin/python" -m pip install -q --disable-pip-version-check -r "$req" >>"$log" 2>&1 || fail "pip install failed"
    echo "$want" > "$venv/.requirements.sha256"
fi

# The tools themselves: the varimp-tools package, editable (the sources stay in tools/varimp_tools), with its
# console scripts in .venv/bin; and the LCM types the build generates (build/gen/lcm/python/varimp) on the
# venv's path through a .pth file, as an editable install puts its own sources there.
pkg=$(cat "$top/tools/pyproject.toml" "$top/tools/VERSION" | sha256sum | cut -d' ' -f1)
if [ "$pkg" != "$(cat "$venv/.package.sha256" 2>/dev/null || true)" ]; then
    "$venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e "$top/tools" \
        >>"$log" 2>&1 || fail "pip install -e tools failed"
    echo "$pkg" > "$venv/.package.sha256"
fi
site=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
echo "$top/build/gen/lcm/python" > "$site/varimp_lcm_types.pth"
