#!/usr/bin/env bash
# The arm64 (AArch64) build, tested under emulation: Debian's cross toolchain (crossbuild-essential-arm64), the
# arm64 -dev packages unpacked into $WS/arm64_root (scripts/arm64_root.sh), the package configured with
# cmake/aarch64-linux-gnu.cmake and SGP_WITH_ROS=OFF (the core, the CPU, XRT and OpenCL backends, the CLI
# tools, the bench and the gtests) in $WS/build_arm64, then test_core and test_cli run under qemu-aarch64
# (NEON kernels included: the exhaustive colour test and the backend-equality tests). SGP_TEST_SHORT=1
# (the default here; SGP_ARM64_FULL=1 for everything) shortens the slow tests, as in the sanitizer job.
# SGP_ARM64_INSN=1 adds the instruction counts, SGP_ARM64_NODELET=1 the nodelet's cross build (both minutes; not in
# CI). Called by test.sh; runs alone too. Prints each step's time. --build-only: install, unpack, build, stop;
# --packages-only: install and unpack, stop (test.sh builds ahead in the background so).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
prepare_workspace
t0=$SECONDS
step() { echo ">> arm64: $* ($((SECONDS - t0)) s)" >&2; }
missing=()
for p in crossbuild-essential-arm64 qemu-user file; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -ne 0 ]; then
  step "installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
ROOT="$WS/arm64_root"
BUILD="$WS/build_arm64"
step "arm64 packages"
"$REPO/scripts/arm64_root.sh" "$ROOT" ocl-icd-opencl-dev opencl-headers
[ "${1:-}" != --packages-only ] || { step "unpacked"; exit 0; }
step "configure"
log="$WS/arm64_build.log"
cmake -S "$REPO" -B "$BUILD" -DCMAKE_TOOLCHAIN_FILE="$REPO/cmake/aarch64-linux-gnu.cmake" -DSGP_ARM64_ROOT="$ROOT" \
  -DSGP_WITH_ROS=OFF -DCMAKE_BUILD_TYPE=Release "${CCACHE[@]}" >"$log" 2>&1 || { show_tail "$log" 40; exit 1; }
grep -q "XRT backend ON" "$log" || { show_tail "$log" 40; echo "!! arm64: the XRT backend was not configured" >&2; exit 1; }
step "build (-j2)"
targets=(test_core test_cli estimate render bench calibrate_colors accuracy paper_experiment)
make -C "$BUILD" -j2 "${targets[@]}" >>"$log" 2>&1 || { grep -E "error|Error" "$log" | head -n 30 >&2; show_tail "$log" 30; exit 1; }
for t in "${targets[@]}"; do
  file -L "$BUILD/lib/stereo_ga_pose/$t" | grep -q "ARM aarch64" || { echo "!! arm64: $t is not an arm64 executable" >&2; exit 1; }
done
[ "${1:-}" != --build-only ] || { step "built"; exit 0; }
# qemu-aarch64 -L: the root is the guest's / (it links the toolchain's C library and loader: arm64_root.sh).
WRAP="qemu-aarch64 -L $ROOT"
export SGP_TEST_EXEC_WRAPPER="$WRAP"
[ -n "${SGP_ARM64_FULL:-}" ] || export SGP_TEST_SHORT=1
step "estimate --list-backends under qemu"
$WRAP "$BUILD/lib/stereo_ga_pose/estimate" --list-backends >&2
# Under emulation the whole test_core takes 30 minutes (all 100 tests passed here so; SGP_ARM64_FULL=1 runs
# them). By default: what an architecture can change, i.e. every kernel's bit-identity with the reference (the
# exhaustive colour test, fitness at every SIMD level, rectified and raw, the HLS C simulation, the device GAs'
# operators), the device backends' failure paths, the parameter and model files and the rig's geometry. Whole
# estimations end to end run in test_cli (estimate on rendered pairs, calibrate_colors).
filter='Hsv.*:HueWindow.*:ColorClass.*:Classify.*:Fitness.*:RawCamera.EverySimdLevelMatchesTheReference:HlsKernel.*'
filter+=':DeviceGa.Philox*:DeviceGa.Mutation*:DeviceGa.EveryDeviceGaBreeds*:Registry.*:Selection.*:Xrt.*:Xrt/*'
filter+=':OpenCl.*:Fallback.*:ThreadPool.*:Backends.*:Pose.*:SearchSpace.*:GaParams.*:ObjectModel.*:Model.*:Params.*'
filter+=':Schema.*:StereoRig.*:CameraCalibration.*:Calibration.*:Primitives.*:GeneticSearch.DeterministicForASeed'
# OpenCL is absent under qemu and the HLS C simulation is HlsKernel.*: the rendered-frames comparison adds 46 s.
filter+='-Fitness.BackendsMatchTheReferenceOnRenderedFrames'
[ -z "${SGP_ARM64_FULL:-}" ] || filter='*'
mkdir -p "$WS/test_results_arm64"
# test_core and test_cli at once (each mostly one emulated thread; CI has two cores). test_cli without the bench
# summary (minutes under emulation): the bench runs below, as the instruction probe; nor the paired timing of
# accuracy rows (portable code, minutes under emulation), which the native job runs.
run_one() {  # test filter
  (cd "$REPO" && $WRAP "$BUILD/lib/stereo_ga_pose/$1" --gtest_filter="$2" --gtest_output="xml:$WS/test_results_arm64/$1.xml" \
    >"$WS/arm64_$1.log" 2>&1)
}
cli_filter='-BenchSummary.*:AccuracyPairedTiming.*'
[ -z "${SGP_ARM64_FULL:-}" ] || cli_filter='*'
step "test_core and test_cli under qemu-aarch64"
run_one test_core "$filter" &
core_pid=$!
run_one test_cli "$cli_filter" &
cli_pid=$!
status=0
wait "$core_pid" || status=1
wait "$cli_pid" || status=1
for t in test_core test_cli; do
  grep -E "^\[  FAILED|Failure" -A3 "$WS/arm64_$t.log" >&2 || true
  grep -E "^\[  (PASSED|FAILED)|tests? skipped|kernels tested" "$WS/arm64_$t.log" | sed "s/^/   arm64 $t: /" >&2 || true
done
[ "$status" -eq 0 ] || { echo "!! arm64 tests failed (logs: $WS/arm64_test_*.log)" >&2; exit 1; }
step "bench --probe (the NEON kernels alone)"
for k in classify fitness; do
  $WRAP "$BUILD/lib/stereo_ga_pose/bench" --probe "$k" neon 1 >&2 || { echo "!! arm64: bench --probe $k neon failed" >&2; exit 1; }
done
# Instruction counts (scripts/arm64_insn_count.sh, about 4 minutes): SGP_ARM64_INSN=1; the table in docs/arm64.md came
# from it.
if [ -n "${SGP_ARM64_INSN:-}" ]; then
  step "instructions per kernel, NEON and scalar (qemu)"
  "$REPO/scripts/arm64_insn_count.sh" "$BUILD" "$ROOT" | tee "$WS/arm64_insn_count.txt" | sed "s/^/   /" >&2
fi
# The nodelet too (SGP_ARM64_NODELET=1): Debian's arm64 ROS -dev packages and catkin unpacked into a second
# root, the package configured with SGP_WITH_ROS=ON, the nodelet and the node built (not run: no arm64 roscore
# here). About 10 minutes more, so not in CI.
if [ -n "${SGP_ARM64_NODELET:-}" ]; then
  step "the nodelet, cross-built against Debian's arm64 ROS packages"
  ros_root="$WS/arm64_ros_root"
  "$REPO/scripts/arm64_root.sh" "$ros_root" ocl-icd-opencl-dev opencl-headers catkin ros-message-generation \
    libroscpp-dev libnodeletlib-dev libcv-bridge-dev libimage-transport-dev libtf2-ros-dev librosbag-dev \
    libdiagnostic-updater-dev libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure \
    libcamera-calibration-parsers-dev libstereo-image-proc-dev libstd-srvs-dev libvisualization-msgs-dev \
    libdiagnostic-msgs-dev libtf2-geometry-msgs-dev ros-std-msgs ros-geometry-msgs
  ros_build="$WS/build_arm64_ros"
  cmake -S "$REPO" -B "$ros_build" -DCMAKE_TOOLCHAIN_FILE="$REPO/cmake/aarch64-linux-gnu.cmake" \
    -DSGP_ARM64_ROOT="$ros_root" -DSGP_WITH_ROS=ON -DCATKIN_DEVEL_PREFIX="$ros_build/devel" \
    -DCMAKE_BUILD_TYPE=Release "${CCACHE[@]}" >"$WS/arm64_ros_build.log" 2>&1 &&
    make -C "$ros_build" -j2 stereo_ga_pose_nodelet stereo_ga_pose_node >>"$WS/arm64_ros_build.log" 2>&1 ||
    { show_tail "$WS/arm64_ros_build.log" 40; echo "!! arm64: the nodelet's cross build failed" >&2; exit 1; }
  file -L "$ros_build/devel/lib/libstereo_ga_pose_nodelet.so" | grep -q "ARM aarch64" ||
    { echo "!! arm64: the nodelet is not an arm64 library" >&2; exit 1; }
fi
step "done: the arm64 build's core and CLI tests pass under qemu"
