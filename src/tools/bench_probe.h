// bench --probe and --probe-ranges: one kernel and nothing else, for counting its instructions under an emulator.
#pragma once

#include <string>

namespace stereo_ga_pose
{
namespace bench
{
// --probe: one kernel, nothing else, for counting its instructions under an emulator (scripts/arm64_insn_count.sh
// runs it under qemu-aarch64 with the code of the two libraries below logged): `count` classifications of a
// 640x480 frame, or `count` paper generations (40 poses, 24 + 24 points) at one SIMD level. No renderer, no
// reference classification: what runs inside those libraries is the kernel, its setup and the classifier's
// tables, and a run with count 0 gives that setup to subtract. --probe-ranges prints the libraries' code.
int probeRanges();
int probe(const std::string& what, const std::string& level_name, int count);

// --workload: one fixed, deterministic workload of scripts/perf_counts.sh, `count` times inside
// sgp_counted_region() (the function callgrind's --toggle-collect names), its setup outside: classify (one
// 640x480 image), fitness_generation (the paper workload: 40 poses, 24 + 24 points), refine (one refinement from a
// pose 3 mm and 1 degree off), tracked_frame (one tracked frame of a moving sequence), cold_frames (the cold frames
// of 8 fixed pairs with noise and JPEG, unbudgeted: `count` rounds of all 8). Prints the SIMD level it ran at.
int workload(const std::string& what, int count);

}  // namespace bench
}  // namespace stereo_ga_pose
