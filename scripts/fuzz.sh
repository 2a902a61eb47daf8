#!/usr/bin/env bash
# Builds the libFuzzer targets (test/fuzz, clang with ASan + UBSan) and runs each for SECONDS (default 60) on
# a working copy of its seed corpus (test/fuzz/corpus/<target>). A crash, a sanitizer report, a timeout or an
# out-of-memory fails the run and leaves the input under $WS/fuzz/artifacts/ (make it a regression test). Two
# targets run at a time (each is one thread). --build-only: build, stop (test.sh builds ahead in the background so).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
seconds="${1:-60}"
[[ "$seconds" =~ ^[0-9]+$ || "$seconds" = --build-only ]] || { echo "usage: $0 [SECONDS | --build-only]" >&2; exit 2; }
PACKAGES+=(clang libclang-rt-14-dev)
install_deps
out="$WS/fuzz"
mkdir -p "$out/artifacts"
log="$out/build.log"
echo ">> fuzz targets: building with clang in $out/build" >&2
(cmake -S "$REPO/test/fuzz" -B "$out/build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=None >"$log" 2>&1 &&
  cmake --build "$out/build" -j2 >>"$log" 2>&1) || { show_tail "$log" 60; echo "!! fuzz build failed" >&2; exit 1; }
[ "$seconds" != --build-only ] || exit 0
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
fuzz_one() {  # target
  local t="$1" work="$out/corpus/$1"
  mkdir -p "$work"
  cp -n "$REPO/test/fuzz/corpus/$t/"* "$work/" 2>/dev/null || true
  "$out/build/fuzz_$t" "$work" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=20000 \
    -artifact_prefix="$out/artifacts/${t}_" -print_final_stats=1 >"$out/fuzz_$t.log" 2>&1
}
report() {  # target, its exit status
  local t="$1" flog="$out/fuzz_$1.log"
  if [ "$2" -eq 0 ]; then
    echo "   fuzz $t: $(grep -E '^stat::number_of_executed_units' "$flog" | awk '{print $2}') runs in ${seconds} s, no failure" >&2
  else
    echo "!! fuzz $t failed:" >&2
    grep -E -m 3 -A 15 "ERROR: |runtime error:|deadly signal|Timeout|out-of-memory" "$flog" >&2 || show_tail "$flog" 30
    ls "$out/artifacts/${t}_"* >&2 2>/dev/null || true
  fi
}
status=0
targets=(model calibration params image_message estimate)
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  pair=("${targets[@]:i:2}")
  pids=()
  for t in "${pair[@]}"; do
    fuzz_one "$t" &
    pids+=($!)
  done
  for j in "${!pair[@]}"; do
    rc=0
    wait "${pids[$j]}" || rc=$?
    report "${pair[$j]}" "$rc"
    [ "$rc" -eq 0 ] || status=1
  done
done
exit "$status"
