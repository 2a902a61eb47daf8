#!/usr/bin/env bash
# Runs the whole test suite from a fresh clone: installs what is missing, builds, checks formatting and
# catkin_lint, runs every gtest (and later rostest) and fails when any test fails.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_deps

echo ">> clang-format check" >&2
cd "$REPO"
mapfile -t sources < <(git ls-files '*.cpp' '*.h' '*.hpp' 2>/dev/null || find src include test kernel -name '*.[ch]pp' -o -name '*.h')
clang-format --dry-run --Werror "${sources[@]}"

echo ">> catkin_lint" >&2
catkin_lint -W2 "$REPO"  # fails on errors; warnings are shown

echo ">> build" >&2
build
echo ">> tests" >&2
rm -rf "$WS/build/test_results"
(cd "$WS" && catkin_make run_tests -j2 >"$WS/test.log" 2>&1) || true
grep -E "^\[( +OK|  FAILED|  PASSED|==========)" "$WS/test.log" | grep -v "^\[       OK" >&2 || true
echo ">> demo smoke test (README command 1)" >&2
"$REPO/scripts/demo.sh" >"$WS/demo_smoke.log" 2>&1 || { tail -n 40 "$WS/demo_smoke.log" >&2; echo "!! demo failed" >&2; exit 1; }
grep -q "poses published: [1-9]" "$WS/demo_smoke.log" || { cat "$WS/demo_smoke.log" >&2; echo "!! demo published no pose" >&2; exit 1; }
catkin_test_results --verbose "$WS/build/test_results"
