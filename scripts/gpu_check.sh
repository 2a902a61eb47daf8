#!/usr/bin/env bash
# The GPU check of the device GA, for a machine with a GPU; CI never has one and nothing in CI
# depends on this script. Builds the workspace (scripts/common.sh: installs what is missing when the Debian
# archive is reachable, else uses what is there), picks the GPU's OpenCL platform (NVIDIA's ICD, or PoCL's CUDA
# device), runs the identity tests on it (opencl_ga and opencl against the host GA and the CPU reference) and
# prints the bench keys of the device paths. Keep it under 5 minutes:  timeout 300 scripts/gpu_check.sh
set -eo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_deps || echo "!! could not install missing packages (no archive?): building with what is there" >&2
build -DCATKIN_ENABLE_TESTING=ON
make -C "$WS/build" -j"$(nproc)" tests >"$WS/build_tests.log" 2>&1 || { tail -n 40 "$WS/build_tests.log" >&2; exit 1; }

echo ">> OpenCL platforms and devices:"
clinfo -l 2>/dev/null || echo "(clinfo missing)"
if ! clinfo -l 2>/dev/null | grep -qiE "nvidia|cuda|gpu"; then
  echo "!! no GPU OpenCL device (need NVIDIA's ICD, /etc/OpenCL/vendors/nvidia.icd, or pocl-cuda)" >&2
  exit 3
fi
export SGP_TEST_OPENCL_DEVICE_TYPE=gpu  # the tests and the bench take the GPU, not PoCL's CPU device
echo ">> identity on the GPU: device GA vs host GA, fitness kernel vs the CPU reference"
"$BIN/test_core" --gtest_filter='DeviceGa.*:OpenCl.*' 2>&1 | grep -E "^\[ +(OK|FAILED|SKIPPED|PASSED) |Failure|device" || true
"$BIN/test_core" --gtest_filter='DeviceGa.*:OpenCl.*' >/dev/null 2>&1 && echo "identity: PASSED" || echo "identity: FAILED"
echo ">> bench keys (one run each)"
"$BIN/bench" --benchmark_filter='BM_GaGeneration|BM_Frame/defaults|BM_FrameTracking|BM_FitnessGeneration/opencl/40$' \
  --benchmark_min_time=0.5 2>&1 | grep -E "^BM_|ERROR"
