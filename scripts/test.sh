#!/usr/bin/env bash
# Runs the whole test suite from a fresh clone: installs what is missing, builds, checks formatting and
# catkin_lint, runs every gtest and rostest, the demo, the no-device build's tests, the install space, the
# sanitizer build's tests, the arm64 build's tests under qemu and the fuzz targets (SGP_FUZZ_SECONDS each,
# default 25), and fails when any of them fails, printing the failing test's name and message or the failing
# step's log tail. Each step's heading says when it started (minutes since the start), for CI's time budget.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
phase() { echo ">> $* (at $((SECONDS / 60)) min $((SECONDS % 60)) s)" >&2; }
install_deps
ensure_ros_hostname
export SGP_POVRAY_CACHE="$WS/povray_scenes"  # the POV-Ray scenes of test_core, rendered once for every build

phase "clang-format check"
cd "$REPO"
mapfile -t sources < <(git ls-files '*.cpp' '*.h' '*.hpp' 2>/dev/null || find src include test kernel -name '*.[ch]pp' -o -name '*.h')
clang-format --dry-run --Werror "${sources[@]}"

phase "catkin_lint"
catkin_lint -W1 --strict "$REPO"  # any warning fails; the notices (-W2) are style hints, shown by hand

phase "build"
build
# The four other builds (no-device, sanitizers, arm64, fuzz targets), one after the other in the background at the
# lowest priority, from here on: the rostests, the demos, the instruction counts and the one-thread test runs leave
# a core idle most of their time, and these builds take it. Each job below first waits for its own build, which
# then finds nothing left to do. A build that fails fails its job, with the build's log.
ahead="$WS/builds_ahead"
rm -rf "$ahead"
# In its own process group (setsid), so that an early exit stops the whole of it.
# (--wait: were setsid to fork, $! still lives as long as the builds.)
setsid --wait nice -n 19 "$REPO/scripts/build_ahead.sh" "$ahead" &
ahead_pid=$!
trap 'kill -- "-$ahead_pid" 2>/dev/null || true' EXIT
trap 'exit 130' INT TERM
built() {  # job: waits for its build ahead; fails, with the build's log, when it failed or the builds ended without it
  [ -f "$ahead/$1.rc" ] || echo "   waiting for the $1 build (in the background since the main build)" >&2
  while [ ! -f "$ahead/$1.rc" ]; do
    if ! kill -0 "$ahead_pid" 2>/dev/null && [ ! -f "$ahead/$1.rc" ]; then
      show_tail "$ahead/$1.log" 60
      echo "!! the builds ahead ended without a status for $1 (logs: $ahead)" >&2
      return 1
    fi
    sleep 2
  done
  [ "$(cat "$ahead/$1.rc")" -eq 0 ] || { show_tail "$ahead/$1.log" 60; return 1; }
}
phase "tests"
rm -rf "$WS/build/test_results"
(cd "$WS" && catkin_make run_tests -j2 >"$WS/test.log" 2>&1) || true
grep -E "^\[( +OK|  FAILED|  PASSED|==========)|^ \* (TESTS|FAILURES|ERRORS)|^\[ROSTEST\]|SKIPPED" "$WS/test.log" |
  grep -v "^\[       OK" >&2 || true
failed=()
phase "demo smoke test (README command 1)"
if ! "$REPO/scripts/demo.sh" >"$WS/demo_smoke.log" 2>&1; then
  show_tail "$WS/demo_smoke.log" 40
  failed+=("demo")
elif ! grep -q "poses published: [1-9]" "$WS/demo_smoke.log"; then
  cat "$WS/demo_smoke.log" >&2
  failed+=("demo (no pose)")
fi
phase "servo demo smoke test (demo.sh --servo)"
if ! "$REPO/scripts/demo.sh" --servo >"$WS/servo_smoke.log" 2>&1; then
  show_tail "$WS/servo_smoke.log" 40
  failed+=("servo demo")
elif ! grep -q "converged (within 1 mm and 0.2 deg) after" "$WS/servo_smoke.log"; then
  cat "$WS/servo_smoke.log" >&2
  failed+=("servo demo (did not converge)")
fi
phase "instruction counts (scripts/perf_counts.sh, baseline test/perf_counts.baseline)"
if ! "$REPO/scripts/perf_counts.sh" --bench "$WS/devel/lib/stereo_ga_pose/bench" >"$WS/perf_counts.log" 2>&1; then
  cat "$WS/perf_counts.log" >&2
  failed+=("instruction counts")
else
  grep "^perf_counts:" "$WS/perf_counts.log" >&2 || true
fi
phase "install space"
"$REPO/scripts/test_install.sh" || failed+=("install space")
phase "no-device build"
built test_nodevice && "$REPO/scripts/test_nodevice.sh" || failed+=("no-device build")
phase "sanitizers"
built test_sanitizers && "$REPO/scripts/test_sanitizers.sh" || failed+=("sanitizers")
phase "arm64 build under qemu"
built test_arm64 && "$REPO/scripts/test_arm64.sh" || failed+=("arm64")
phase "fuzzing (${SGP_FUZZ_SECONDS:-25} s per target)"
built fuzz && "$REPO/scripts/fuzz.sh" "${SGP_FUZZ_SECONDS:-25}" || failed+=("fuzzing")

phase "results"
if ! catkin_test_results --verbose "$WS/build/test_results" >"$WS/test_results.txt" 2>&1; then
  # The failing tests by name, with their messages, what roslaunch/rostest said, and the end of their logs.
  grep -E "failure|error|Failure|FAILED" -A6 "$WS/test_results.txt" | head -n 120 >&2 || true
  grep -E "RLException|Exception:|\[ROSTEST\]|FAILURE|Unable to" "$WS/test.log" | sort | uniq -c | head -n 20 >&2 || true
  tail -n 3 "$WS/test_results.txt" >&2
  while read -r xml; do
    name="$(basename "$xml" .xml)"
    echo "!! failing test file: $name" >&2
    case "$name" in
      rostest-*) for log in $(ls -t "$ROS_HOME"/log/rostest-*.log 2>/dev/null | head -n 3); do show_tail "$log" 25; done ;;
    esac
  done < <(grep -lE '<(failure|error)' -r "$WS/build/test_results" --include='*.xml' 2>/dev/null)
  failed+=("catkin tests")
else
  tail -n 1 "$WS/test_results.txt" >&2
fi
if [ ${#failed[@]} -ne 0 ]; then
  echo "!! failed: ${failed[*]}" >&2
  exit 1
fi
phase "all tests passed"
