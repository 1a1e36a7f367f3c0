#!/usr/bin/env bash
# What make cross-aarch64 needs beyond tools/install-deps.sh, idempotently: the arm64 cross compiler and
# qemu-aarch64 (Debian), glib for arm64 (Debian multiarch: adds the arm64 architecture to dpkg), and LCM
# 1.5.3 for arm64 from its PyPI wheel (lib/liblcm.a, include/) unpacked into $1.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
dest=$1
log="$top/build/deps.log"
mkdir -p "$top/build"
fail() { echo "install-cross-deps: $1 (see $log)" >&2; tail -n 20 "$log" >&2 || true; exit 1; }
sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
packages=(g++-aarch64-linux-gnu qemu-user libglib2.0-dev:arm64)
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
    echo "install-cross-deps: installing ${missing[*]}"
    dpkg --print-foreign-architectures | grep -qx arm64 || $sudo dpkg --add-architecture arm64
    { $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"; } \
        >>"$log" 2>&1 || fail "apt-get install failed"
fi
if [ ! -f "$dest/lib/liblcm.a" ]; then
    echo "install-cross-deps: LCM 1.5.3 for arm64 (PyPI wheel) into $dest"
    wheels="$top/build/wheels-arm64"
    "$top/.venv/bin/python" -m pip download -q --no-deps --only-binary=:all: --platform manylinux_2_28_aarch64 \
        --python-version 3.11 lcm==1.5.3 -d "$wheels" >>"$log" 2>&1 || fail "pip download lcm (arm64) failed"
    mkdir -p "$dest"
    "$top/.venv/bin/python" -m zipfile -e "$wheels"/lcm-1.5.3-*manylinux_2_28_aarch64.whl "$dest"
fi
