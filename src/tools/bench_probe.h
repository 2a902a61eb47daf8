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

}  // namespace bench
}  // namespace stereo_ga_pose
