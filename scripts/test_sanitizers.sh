#!/usr/bin/env bash
# The core, the CLI tools and the gtests built with AddressSanitizer and UndefinedBehaviorSanitizer (with
# float-cast-overflow), in their own build folder, then run; any report fails the job. SGP_TEST_SHORT=1 keeps
# the slowest tests short. Suppressions (test/sanitizers/lsan.supp) cover third-party libraries only.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_deps
prepare_workspace
flags="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
# GCC's -Wmaybe-uninitialized gives false positives inside libstdc++ (std::regex, std::function) once the
# sanitizers instrument the code; the warning stays on in the normal build.
log="$WS/asan_build.log"
echo ">> sanitizer build (ASan + UBSan) in $WS/build_asan" >&2
(cd "$WS" && catkin_make -j2 --build build_asan -DCATKIN_DEVEL_PREFIX="$WS/devel_asan" -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DCMAKE_CXX_FLAGS="$flags -Wno-maybe-uninitialized" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
  -DCMAKE_SHARED_LINKER_FLAGS="$flags" "${CCACHE[@]}" test_core test_cli estimate render bench >"$log" 2>&1) ||
  { show_tail "$log" 60; echo "!! sanitizer build failed" >&2; exit 1; }
# This build's (instrumented) libraries first, not a sourced devel space's.
export LD_LIBRARY_PATH="$WS/devel_asan/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=0:exitcode=86"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$REPO/test/sanitizers/lsan.supp:print_suppressions=0"
export SGP_TEST_SHORT=1
status=0
for t in test_core test_cli; do
  out="$WS/asan_$t.log"
  (cd "$REPO" && "$WS/devel_asan/lib/stereo_ga_pose/$t" >"$out" 2>&1) || status=1
  if grep -qE "ERROR: (Address|Leak)Sanitizer|runtime error:" "$out"; then
    status=1
    grep -E -m 5 -A 12 "ERROR: (Address|Leak)Sanitizer|runtime error:" "$out" >&2
  fi
  grep -E "^\[  (PASSED|FAILED)" "$out" | sed "s/^/   sanitizers $t: /" >&2 || true
  [ "$status" -eq 0 ] || { show_tail "$out" 30; break; }
done
[ "$status" -eq 0 ] || { echo "!! sanitizer job failed" >&2; exit 1; }
echo ">> sanitizers: no report" >&2
