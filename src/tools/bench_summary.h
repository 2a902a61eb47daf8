// bench --summary and --repeat N: runs the registered cases and prints one `name: value` line per headline figure
// (a contract: scripts read the keys), with the paper's figures beside ours.
#pragma once

#include <vector>

#include "bench_cases.h"

namespace stereo_ga_pose
{
namespace bench
{
/// Runs `cases` and prints the keys: each timed case `repeat` times (0: 3) and its median, the figure Google
/// Benchmark prints as that case's `_median` aggregate; `all`: longer runs (0.5 s per case, 2 s per frame case,
/// instead of 0.05 s and 0.2 s); `quick`: a smoke run of the same code with a few iterations per case (sanitizer
/// builds), whose figures mean nothing. The exit status.
int summary(std::vector<Case>& cases, int repeat, bool quick, bool all);

}  // namespace bench
}  // namespace stereo_ga_pose
