#!/usr/bin/env bash
# The builds of test.sh's later jobs (no-device, sanitizers, arm64, fuzz targets), one after the other, each job's
# script with --build-only: its log in DIR/<job>.log and, once it ends, its exit status in DIR/<job>.rc. test.sh
# starts it in the background at the lowest priority after the main build, and each job waits for its .rc.
set -uo pipefail
dir="$1"
# test.sh starts this in its own session (setsid), so that an early exit can stop the whole group; with the
# kernel's autogroups (Debian's default) a session is its own scheduling group, which a process's nice does not
# reach: CPU time is shared between groups first, and these builds at nice 19 still took half the machine from the
# tests (their phase 10.3 -> 16.4 minutes on two cores). The group's own nice is set too.
[ ! -w /proc/self/autogroup ] || echo 19 >/proc/self/autogroup 2>/dev/null || true
mkdir -p "$dir"
# The arm64 packages first: mostly a download, while the rostests leave the machine idle. Fetched later, beside
# the sanitizer tests' three processes, the niced download took 14.6 minutes instead of half a minute and held
# back the arm64 build. Its failure is the arm64 build's (which tries again).
"$(dirname "${BASH_SOURCE[0]}")/test_arm64.sh" --packages-only >"$dir/test_arm64_packages.log" 2>&1
for job in test_nodevice test_sanitizers test_arm64 fuzz; do
  "$(dirname "${BASH_SOURCE[0]}")/$job.sh" --build-only >"$dir/$job.log" 2>&1
  echo $? >"$dir/$job.rc.part" && mv "$dir/$job.rc.part" "$dir/$job.rc"  # whole, for the poll
done
