#!/usr/bin/env bash
# The build a ROS user without XRT, OpenCL or ViSP gets: the package configured with SGP_WITH_OPENCL=OFF,
# SGP_WITH_XRT=OFF and SGP_WITH_VISP=OFF (no servo) in its own build and devel folders, then the core and CLI
# tests, which must pass (device tests skip and the registry says the backends are not built). Called by test.sh; runs alone too. The tests run
# in their short mode (SGP_TEST_SHORT=1, as in the sanitizer job): what this job checks is that every path works
# without the devices; the statistical thresholds are the main build's, on the same code. --build-only: build,
# check the options, stop (test.sh builds ahead in the background so).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_deps
prepare_workspace
log="$WS/nodevice_build.log"
echo ">> no-device build (SGP_WITH_OPENCL=OFF SGP_WITH_XRT=OFF SGP_WITH_VISP=OFF) in $WS/build_nodevice" >&2
(cd "$WS" && catkin_make -j2 --build build_nodevice -DCATKIN_DEVEL_PREFIX="$WS/devel_nodevice" \
  -DCMAKE_BUILD_TYPE=Release -DSGP_WITH_OPENCL=OFF -DSGP_WITH_XRT=OFF -DSGP_WITH_VISP=OFF "${CCACHE[@]}" \
  test_core test_cli estimate >"$log" 2>&1) || { show_tail "$log" 60; echo "!! no-device build failed" >&2; exit 1; }
grep -q "SGP_WITH_OPENCL:BOOL=OFF" "$WS/build_nodevice/CMakeCache.txt" && grep -q "SGP_WITH_XRT:BOOL=OFF" "$WS/build_nodevice/CMakeCache.txt" ||
  { show_tail "$log" 60; echo "!! the no-device options were not applied" >&2; exit 1; }
[ "${1:-}" != --build-only ] || exit 0
# This build's libraries first: a sourced devel space would otherwise lend its (device-enabled) ones.
export LD_LIBRARY_PATH="$WS/devel_nodevice/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
if grep -q "libOpenCL\|libxrt" < <(ldd "$WS/devel_nodevice/lib/stereo_ga_pose/estimate"); then
  echo "!! the no-device estimate links OpenCL or XRT" >&2
  exit 1
fi
"$WS/devel_nodevice/lib/stereo_ga_pose/estimate" --list-backends | grep -q "opencl (not built)" || {
  echo "!! estimate --list-backends does not say opencl is not built" >&2
  exit 1
}
mkdir -p "$WS/test_results_nodevice"
export SGP_TEST_SHORT=1
status=0
# Side by side (each mostly one thread; CI has two cores).
tests=(test_core test_cli)
pids=()
for t in "${tests[@]}"; do
  (cd "$REPO" && "$WS/devel_nodevice/lib/stereo_ga_pose/$t" --gtest_output="xml:$WS/test_results_nodevice/$t.xml" \
    >"$WS/nodevice_$t.log" 2>&1) &
  pids+=($!)
done
for i in "${!tests[@]}"; do
  t="${tests[$i]}"
  wait "${pids[$i]}" || { status=1; grep -E "^\[  FAILED|Failure" -A3 "$WS/nodevice_$t.log" >&2 || true; }
  grep -E "^\[  (PASSED|FAILED)|tests? skipped|SKIPPED \]" "$WS/nodevice_$t.log" | sed "s/^/   no-device $t: /" >&2 || true
done
[ "$status" -eq 0 ] || { echo "!! no-device tests failed" >&2; exit 1; }
echo ">> no-device build: core and CLI tests pass" >&2
