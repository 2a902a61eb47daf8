// bench: speed of the stages on the paper workload (40 individuals, 4 spheres, 24 + 24 points, 2 cameras) and
// of whole frames, as Google Benchmark cases. `bench` runs them with Google Benchmark's own output and flags;
// `bench --summary` runs the same cases, shorter (about 40 s in all), and prints one `name: value` line per
// headline figure (a contract: scripts read it) with the paper's figures beside ours: the median of 3 runs of each
// case, as Google Benchmark's `_median` aggregate; `--repeat N` takes N runs, `--all` longer ones (shared VMs vary
// by tens of percent from run to run); `--summary --quick` is a smoke run of the same code with a few iterations per
// case (sanitizer builds), whose figures mean nothing. `--workload NAME N` runs one fixed workload for
// scripts/perf_counts.sh.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <vector>

#include "bench_cases.h"
#include "bench_probe.h"
#include "bench_summary.h"
#include "common.h"

using namespace stereo_ga_pose;
using namespace stereo_ga_pose::bench;

int main(int argc, char** argv)
{
  bool want_summary = false, quick = false, all = false;
  int repeat = 0;  // 0: the summary's own choice
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "--summary") == 0)
    {
      want_summary = true;
    }
    else if (std::strcmp(argv[i], "--quick") == 0)
    {
      quick = true;
    }
    else if (std::strcmp(argv[i], "--all") == 0)
    {
      all = true;
      want_summary = true;
    }
    else if (std::strcmp(argv[i], "--probe-ranges") == 0)
    {
      return probeRanges();
    }
    else if (std::strcmp(argv[i], "--probe") == 0)
    {
      if (i + 3 >= argc)
      {
        std::cerr << "bench: error: --probe needs KERNEL LEVEL COUNT (classify|fitness, scalar|avx2|avx512|neon, n)"
                  << std::endl;
        return tools::kBadInput;
      }
      try
      {
        return probe(argv[i + 1], argv[i + 2], std::max(0, std::atoi(argv[i + 3])));
      }
      catch (const std::exception& e)
      {
        std::cerr << "bench: error: " << e.what() << std::endl;
        return tools::kBadInput;
      }
    }
    else if (std::strcmp(argv[i], "--workload") == 0)
    {
      if (i + 2 >= argc)
      {
        std::cerr << "bench: error: --workload needs NAME COUNT (classify|fitness_generation|refine|tracked_frame|"
                     "cold_frames, n)"
                  << std::endl;
        return tools::kBadInput;
      }
      try
      {
        return workload(argv[i + 1], std::max(0, std::atoi(argv[i + 2])));
      }
      catch (const std::exception& e)
      {
        std::cerr << "bench: error: " << e.what() << std::endl;
        return tools::kBadInput;
      }
    }
    else if (std::strcmp(argv[i], "--repeat") == 0)
    {
      repeat = i + 1 < argc ? std::atoi(argv[++i]) : 0;
      if (repeat < 1 || repeat > 99)
      {
        std::cerr << "bench: error: --repeat needs a count from 1 to 99" << std::endl;
        return tools::kBadInput;
      }
      want_summary = true;
    }
    else
    {
      rest.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(rest.size());
  try
  {
    std::vector<Case> cases = registerCases();
    benchmark::Initialize(&n, rest.data());
    if (want_summary)
    {
      return summary(cases, repeat, quick, all);
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
  }
  catch (const std::exception& e)
  {
    std::cerr << "bench: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }
  return 0;
}
