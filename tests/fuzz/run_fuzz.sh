#!/bin/bash
# make fuzz: builds the libFuzzer targets with clang (ASan + UBSan) in build/fuzz and runs each for
# FUZZ_SECONDS (default 600), FUZZ_JOBS at a time (default 2), from a working copy of its seed corpus
# (build/fuzz/corpus/<target>; tests/fuzz/corpus is never written). Crashes, hangs (-timeout 10 s) and
# sanitizer reports land in out/fuzz/<target>-*, the log in out/fuzz/<target>.log, and a summary in
# out/fuzz/summary.json. Exit status 1 if any target found something. FUZZ_MERGE=1: afterwards merge the
# inputs that reached new coverage into tests/fuzz/corpus (libFuzzer -merge=1), to be committed.
set -euo pipefail
cd "$(dirname "$0")/../.."
SECONDS_EACH=${FUZZ_SECONDS:-600}
JOBS=${FUZZ_JOBS:-2}
TARGETS=(fuzz_frame fuzz_udpmc fuzz_gmr_model fuzz_ctrl_config)
CC=${FUZZ_CC:-clang-14}
CXX=${FUZZ_CXX:-clang++-14}
if ! command -v "$CC" >/dev/null || ! command -v "$CXX" >/dev/null; then
  echo "make fuzz: $CC / $CXX not found (Debian: apt-get install clang-14; or set FUZZ_CC, FUZZ_CXX)" >&2
  exit 2
fi
CC=$CC CXX=$CXX cmake -S . -B build/fuzz -DVARIMP_PYTHON="$PWD/.venv/bin/python" -DVARIMP_FUZZ=ON > build/fuzz-cmake.log 2>&1 \
  || { cat build/fuzz-cmake.log; exit 1; }
cmake --build build/fuzz -j "$JOBS" --target "${TARGETS[@]/%/_fuzz}" > build/fuzz-build.log 2>&1 \
  || { tail -40 build/fuzz-build.log; exit 1; }
mkdir -p out/fuzz
run_one() {
  local t=$1
  rm -rf "build/fuzz/corpus/$t" && mkdir -p "build/fuzz/corpus/$t"
  cp tests/fuzz/corpus/"$t"/* "build/fuzz/corpus/$t/"
  rm -f out/fuzz/"$t"-*
  local rc=0
  build/fuzz/fuzz/"$t"_fuzz -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="out/fuzz/$t-" "build/fuzz/corpus/$t" > "out/fuzz/$t.log" 2>&1 || rc=$?
  local runs
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "out/fuzz/$t.log" | grep -o '[0-9]*$' || echo 0)
  echo "{\"target\": \"$t\", \"seconds\": $SECONDS_EACH, \"runs\": ${runs:-0}, \"exit\": $rc, \"corpus\": $(ls "build/fuzz/corpus/$t" | wc -l), \"findings\": $(ls out/fuzz/"$t"-* 2>/dev/null | wc -l)}" \
    > "out/fuzz/$t.json"
  echo "fuzz: $t: $(cat "out/fuzz/$t.json")"
}
export -f run_one
export SECONDS_EACH
printf '%s\n' "${TARGETS[@]}" | xargs -P "$JOBS" -I{} bash -c 'run_one {}'
{ echo "["; cat out/fuzz/fuzz_*.json | sed '$!s/$/,/'; echo "]"; } > out/fuzz/summary.tmp
rm -f out/fuzz/fuzz_*.json && mv out/fuzz/summary.tmp out/fuzz/summary.json
if [ "${FUZZ_MERGE:-0}" = 1 ]; then
  for t in "${TARGETS[@]}"; do
    build/fuzz/fuzz/"$t"_fuzz -merge=1 "tests/fuzz/corpus/$t" "build/fuzz/corpus/$t" > "out/fuzz/$t-merge.log" 2>&1
    echo "fuzz: $t: tests/fuzz/corpus/$t now $(ls "tests/fuzz/corpus/$t" | wc -l) inputs"
  done
fi
if grep -q '"findings": [1-9]\|"exit": [1-9]' out/fuzz/summary.json; then
  echo "fuzz: findings, see out/fuzz/" >&2
  exit 1
fi
echo "fuzz: no crash, hang or sanitizer report; out/fuzz/summary.json"
