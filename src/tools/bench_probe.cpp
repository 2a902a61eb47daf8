#include "bench_probe.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/imgproc.hpp>

#include "bench_cases.h"
#include "common.h"
#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/refinement.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/accuracy.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

namespace stereo_ga_pose
{
namespace bench
{
int probeRanges()
{
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);)
  {
    if (line.find(" r-xp ") != std::string::npos &&
        (line.find("libstereo_ga_pose_core.so") != std::string::npos ||
         line.find("libstereo_ga_pose_backend_cpu.so") != std::string::npos))
    {
      const std::size_t dash = line.find('-'), space = line.find(' ');
      const unsigned long long lo = std::stoull(line.substr(0, dash), nullptr, 16),
                               hi = std::stoull(line.substr(dash + 1, space - dash - 1), nullptr, 16);
      std::printf("0x%llx..0x%llx\n", lo, hi - 1);
    }
  }
  return 0;
}

int probe(const std::string& what, const std::string& level_name, int count)
{
  SimdLevel level = SimdLevel::kBest;
  for (SimdLevel l : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    level = level_name == simdLevelName(l) ? l : level;
  }
  if (level == SimdLevel::kBest || usableSimdLevel(level) != level)
  {
    std::cerr << "bench: error: --probe level '" << level_name << "' is not a level this CPU has (it has "
              << simdLevelName(cpuSimdLevel()) << " and scalar)" << std::endl;
    return tools::kBadInput;
  }
  const ObjectModel model = tools::loadModelOrDefault("");
  if (what == "classify")
  {
    cv::Mat img(480, 640, CV_8UC3);
    cv::RNG rng(7);
    rng.fill(img, cv::RNG::UNIFORM, 0, 256);
    const LabelClassifier classifier(model.colors, level);
    for (int i = 0; i < count; ++i)
    {
      benchmark::DoNotOptimize(classifier.classify(img, PixelOrder::BGR));
    }
    std::printf("probe: classify %s, %d frames of 640x480\n", simdLevelName(level), count);
    return 0;
  }
  if (what != "fitness")
  {
    std::cerr << "bench: error: --probe '" << what << "': expected classify or fitness" << std::endl;
    return tools::kBadInput;
  }
  // The bench scene's rig and pose, with label images of filled discs where the balls project.
  const StereoRenderer renderer(model, RenderOptions());
  std::mt19937_64 rng(11);
  const Pose truth = renderer.randomPose(rng, 0.5, 1.0, 45.0);
  const StereoRig r = renderer.rig();
  const EvaluationSetup setup = EvaluationSetup::build(model, r);
  LabelImage labels[2];
  for (int cam = 0; cam < 2; ++cam)
  {
    labels[cam].bits = cv::Mat::zeros(480, 640, CV_8UC1);
    for (const auto& sp : setup.spheres)
    {
      Eigen::Vector2d uv;
      double rx = 0, ry = 0;
      if (r.projectSphere(cam, truth.apply(sp.center), sp.radius, &uv, &rx, &ry))
      {
        cv::ellipse(labels[cam].bits, cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y())),
                    cv::Size(static_cast<int>(rx), static_cast<int>(ry)), 0, 0, 360, cv::Scalar(sp.color_bit),
                    cv::FILLED);
      }
    }
  }
  const std::vector<Pose> pop = populationAround(truth, 40, rng);
  CpuFastBackend be(1, level);
  be.configure(setup);
  be.upload(labels[0], labels[1]);
  std::vector<StereoCounts> counts;
  for (int i = 0; i < count; ++i)
  {
    be.evaluate(pop, counts);
    benchmark::DoNotOptimize(counts.data());
  }
  std::printf("probe: fitness %s, %d generations of 40 poses, %d points per camera\n", simdLevelName(level), count,
              setup.pointsPerCamera());
  return 0;
}

}  // namespace bench
}  // namespace stereo_ga_pose
