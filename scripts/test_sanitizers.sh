#!/usr/bin/env bash
# The core, the CLI tools, the gtests and the standalone node (with the nodelet) built with AddressSanitizer and
# UndefinedBehaviorSanitizer (with float-cast-overflow), in their own build folder, then run (the node under
# test/sanitizers/sanitized_node.test); any report fails the job. SGP_TEST_SHORT=1 keeps
# the slowest tests short. Suppressions (test/sanitizers/lsan.supp) cover third-party libraries only. --build-only:
# build, stop (test.sh builds ahead in the background so).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_deps
ensure_ros_hostname
prepare_workspace
flags="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
# -g1: line tables, what the reports' stack traces need (file and line); full -g made the instrumented build 13
# minutes of a fresh run, and a heavy file 40 % slower to compile.
# GCC's -Wmaybe-uninitialized gives false positives inside libstdc++ (std::regex, std::function) once the
# sanitizers instrument the code; the warning stays on in the normal build.
log="$WS/asan_build.log"
echo ">> sanitizer build (ASan + UBSan) in $WS/build_asan" >&2
(cd "$WS" && catkin_make -j2 --build build_asan -DCATKIN_DEVEL_PREFIX="$WS/devel_asan" -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DCMAKE_CXX_FLAGS="$flags -Wno-maybe-uninitialized" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
  -DCMAKE_SHARED_LINKER_FLAGS="$flags" "${CCACHE[@]}" test_core test_cli estimate render bench \
  stereo_ga_pose_node stereo_ga_pose_nodelet stereo_ga_pose_transport test_interface >"$log" 2>&1) ||
  { show_tail "$log" 60; echo "!! sanitizer build failed" >&2; exit 1; }
[ "${1:-}" != --build-only ] || exit 0
# This build's (instrumented) libraries first, not a sourced devel space's.
export LD_LIBRARY_PATH="$WS/devel_asan/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=0:exitcode=86"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$REPO/test/sanitizers/lsan.supp:print_suppressions=0"
export SGP_TEST_SHORT=1
status=0
# test_cli without BenchSummary: instrumented, the bench's summary alone took 17 of the job's 44 minutes here, and
# what it runs (the kernels, the estimator on every backend) is test_core's, sanitized above. The bench's own
# code still runs instrumented: its probe of both kernels, below.
# test_core in two shards (gtest's GTEST_TOTAL_SHARDS) and test_cli, side by side: each is mostly one thread, and
# one after the other they took 14 minutes on two cores, test_core 12 of them.
runs=("test_core 0" "test_core 1" "test_cli 0")
pids=()
for run in "${runs[@]}"; do
  read -r t shard <<<"$run"
  shards=1
  filter="*"
  [ "$t" = test_core ] && shards=2
  [ "$t" = test_cli ] && filter="-BenchSummary.*"
  (cd "$REPO" && GTEST_TOTAL_SHARDS=$shards GTEST_SHARD_INDEX=$shard \
    "$WS/devel_asan/lib/stereo_ga_pose/$t" --gtest_filter="$filter" >"$WS/asan_${t}_$shard.log" 2>&1) &
  pids+=($!)
done
for i in "${!runs[@]}"; do
  read -r t shard <<<"${runs[$i]}"
  out="$WS/asan_${t}_$shard.log"
  wait "${pids[$i]}" || status=1
  if grep -qE "ERROR: (Address|Leak)Sanitizer|runtime error:" "$out"; then
    status=1
    grep -E -m 5 -A 12 "ERROR: (Address|Leak)Sanitizer|runtime error:" "$out" >&2
  fi
  grep -E "^\[  (PASSED|FAILED)" "$out" | sed "s/^/   sanitizers $t (shard $shard): /" >&2 || true
  if ! grep -qE "^\[  PASSED" "$out" || grep -qE "^\[  FAILED" "$out"; then
    status=1
    show_tail "$out" 30
  fi
done
if [ "$status" -eq 0 ]; then
  out="$WS/asan_bench.log"
  for k in classify fitness; do
    "$WS/devel_asan/lib/stereo_ga_pose/bench" --probe "$k" scalar 2 >>"$out" 2>&1 || status=1
  done
  if grep -qE "ERROR: (Address|Leak)Sanitizer|runtime error:" "$out" || [ "$status" -ne 0 ]; then
    status=1
    show_tail "$out" 30
  fi
fi
if [ "$status" -eq 0 ]; then
  # The node: this build's devel space first, so roslaunch runs its node and pluginlib loads its nodelet. ROS's
  # own singletons are never freed, so leak checking is off for the node; every other report stays fatal.
  out="$WS/asan_node.log"
  (set +u && source "$WS/devel_asan/setup.bash" && cd "$REPO" &&
    ASAN_OPTIONS="halt_on_error=1:detect_leaks=0" rostest stereo_ga_pose sanitized_node.test >"$out" 2>&1) || status=1
  if grep -qE "ERROR: AddressSanitizer|runtime error:" "$out"; then
    status=1
    grep -E -m 5 -A 12 "ERROR: AddressSanitizer|runtime error:" "$out" >&2
  fi
  grep -E "^ \* (TESTS|FAILURES|ERRORS)" "$out" | sed "s/^/   sanitizers node: /" >&2 || true
  [ "$status" -eq 0 ] || show_tail "$out" 30
fi
[ "$status" -eq 0 ] || { echo "!! sanitizer job failed" >&2; exit 1; }
echo ">> sanitizers: no report" >&2
