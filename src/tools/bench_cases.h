// The bench's cases: Google Benchmark functions for each stage on the paper workload (40 individuals, 4 spheres,
// 24 + 24 points, 2 cameras) and for whole frames, registered under names the summary reads.
#pragma once

#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/pose.h"

namespace stereo_ga_pose
{
namespace bench
{
constexpr double kPaperCpuMsPerGeneration = 125.0;
constexpr double kPaperFpgaMsPerGeneration = 0.159;

/// A registered case and the name the summary finds it by.
struct Case
{
  std::string name;
  benchmark::internal::Benchmark* bm;
};

/// Registers every case with Google Benchmark (each backend of this build).
std::vector<Case> registerCases();

// n poses around `truth`: a quarter near the optimum, as late generations are, the rest further out.
std::vector<Pose> populationAround(const Pose& truth, int n, std::mt19937_64& rng);

}  // namespace bench
}  // namespace stereo_ga_pose
