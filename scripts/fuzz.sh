#!/usr/bin/env bash
# Builds the libFuzzer targets (test/fuzz, clang with ASan + UBSan) and runs each for SECONDS (default 60) on
# a working copy of its seed corpus (test/fuzz/corpus/<target>). A crash, a sanitizer report, a timeout or an
# out-of-memory fails the run and leaves the input under $WS/fuzz/artifacts/ (make it a regression test).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
seconds="${1:-60}"
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "usage: $0 [SECONDS]" >&2; exit 2; }
PACKAGES+=(clang libclang-rt-14-dev)
install_deps
out="$WS/fuzz"
mkdir -p "$out/artifacts"
log="$out/build.log"
echo ">> fuzz targets: building with clang in $out/build" >&2
(cmake -S "$REPO/test/fuzz" -B "$out/build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=None >"$log" 2>&1 &&
  cmake --build "$out/build" -j2 >>"$log" 2>&1) || { show_tail "$log" 60; echo "!! fuzz build failed" >&2; exit 1; }
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
status=0
for t in model calibration params image_message estimate; do
  work="$out/corpus/$t"
  mkdir -p "$work"
  cp -n "$REPO/test/fuzz/corpus/$t/"* "$work/" 2>/dev/null || true
  flog="$out/fuzz_$t.log"
  if "$out/build/fuzz_$t" "$work" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=20000 \
    -artifact_prefix="$out/artifacts/${t}_" -print_final_stats=1 >"$flog" 2>&1; then
    echo "   fuzz $t: $(grep -E '^stat::number_of_executed_units' "$flog" | awk '{print $2}') runs in ${seconds} s, no failure" >&2
  else
    status=1
    echo "!! fuzz $t failed:" >&2
    grep -E -m 3 -A 15 "ERROR: |runtime error:|deadly signal|Timeout|out-of-memory" "$flog" >&2 || show_tail "$flog" 30
    ls "$out/artifacts/${t}_"* >&2 2>/dev/null || true
  fi
done
exit "$status"
