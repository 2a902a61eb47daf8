#!/usr/bin/env bash
# The builds of test.sh's later jobs (no-device, sanitizers, arm64, fuzz targets), one after the other, each job's
# script with --build-only: its log in DIR/<job>.log and, once it ends, its exit status in DIR/<job>.rc. test.sh
# starts it in the background at the lowest priority after the main build, and each job waits for its .rc.
set -uo pipefail
dir="$1"
mkdir -p "$dir"
for job in test_nodevice test_sanitizers test_arm64 fuzz; do
  "$(dirname "${BASH_SOURCE[0]}")/$job.sh" --build-only >"$dir/$job.log" 2>&1
  echo $? >"$dir/$job.rc.part" && mv "$dir/$job.rc.part" "$dir/$job.rc"  # whole, for the poll
done
