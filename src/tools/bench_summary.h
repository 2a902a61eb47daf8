// bench --summary and --repeat N: runs the registered cases and prints one `name: value` line per headline figure
// (a contract: scripts read the keys), with the paper's figures beside ours.
#pragma once

#include <vector>

#include "bench_cases.h"

namespace stereo_ga_pose
{
namespace bench
{
/// Runs `cases` `repeat` times and prints the keys (each a median over the repeats); `quick`: a smoke run of the
/// same code with a few iterations per case (sanitizer builds), whose figures mean nothing. The exit status.
int summary(std::vector<Case>& cases, int repeat, bool quick);

}  // namespace bench
}  // namespace stereo_ga_pose
