#include "bench_probe.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <opencv2/imgproc.hpp>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define SGP_HAVE_CALLGRIND 1
#endif

#include "bench_cases.h"
#include "common.h"
#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/pose_estimator.h"
#include "stereo_ga_pose/core/refinement.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/accuracy.h"
#include "stereo_ga_pose/render/independent_scenes.h"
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

// Outside any namespace and never inlined, so that callgrind's --toggle-collect=sgp_counted_region counts exactly
// the calls it makes.
// Under callgrind --instr-atstart=no, the setup before it runs uninstrumented (several times faster); the macros do
// nothing outside valgrind.
extern "C" __attribute__((noinline)) void sgp_counted_region(const std::function<void()>* body, int count)
{
#ifdef SGP_HAVE_CALLGRIND
  CALLGRIND_START_INSTRUMENTATION;
#endif
  for (int i = 0; i < count; ++i)
  {
    (*body)();
  }
  asm volatile("" ::: "memory");
#ifdef SGP_HAVE_CALLGRIND
  CALLGRIND_STOP_INSTRUMENTATION;
#endif
}

namespace stereo_ga_pose
{
namespace bench
{
int workload(const std::string& what, int count)
{
  const ObjectModel model = tools::loadModelOrDefault("");
  const StereoRenderer renderer(model, RenderOptions());
  std::mt19937_64 rng(11);
  const Pose truth = renderer.randomPose(rng, 0.5, 1.0, 45.0);
  cv::Mat left, right;
  renderer.render(truth, SceneExtras(), 5, &left, &right);
  const LabelClassifier classifier(model.colors);
  std::function<void()> body;
  // Objects the bodies use, made here (outside the counted region).
  EstimatorParams params;
  params.ga.max_frame_ms = 0.0;  // no clock in what is counted
  const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  StereoFrame frame;
  std::unique_ptr<CpuFastBackend> backend;
  std::vector<Pose> pop;
  std::vector<StereoCounts> counts;
  std::unique_ptr<PoseEstimator> est;
  std::vector<cv::Mat> ls, rs;
  std::size_t next = 0;
  Pose start = truth;
  if (what == "classify")
  {
    body = [&] { benchmark::DoNotOptimize(classifier.classify(left, PixelOrder::BGR)); };
  }
  else if (what == "fitness_generation" || what == "refine")
  {
    frame.images[0] = left;
    frame.images[1] = right;
    frame.labels =
        StereoLabels(classifier.classify(left, PixelOrder::BGR), classifier.classify(right, PixelOrder::BGR));
    pop = populationAround(truth, 40, rng);
    backend = std::make_unique<CpuFastBackend>(1);
    backend->configure(setup);
    backend->upload(frame.labels.left, frame.labels.right);
    start.t += Eigen::Vector3d(0.002, -0.001, 0.002);
    start.q = (Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized())) * truth.q)
                  .normalized();
    if (what == "fitness_generation")
    {
      body = [&]
      {
        backend->evaluate(pop, counts);
        benchmark::DoNotOptimize(counts.data());
      };
    }
    else
    {
      body = [&] { benchmark::DoNotOptimize(refinePose(setup, frame, start, params.refine)); };
    }
  }
  else if (what == "tracked_frame")
  {
    params.tracking.enabled = true;
    for (const Pose& p : renderer.movingSequence(12, 30.0, 8))
    {
      cv::Mat l, r;
      renderer.render(p, SceneExtras(), 1, &l, &r);
      ls.push_back(l);
      rs.push_back(r);
    }
    est = makePoseEstimator(model, renderer.rig(), params);
    est->estimate(ls[0], rs[0], PixelOrder::BGR);  // the cold start, not counted
    next = 1;
    body = [&]
    {
      benchmark::DoNotOptimize(est->estimate(ls[next], rs[next], PixelOrder::BGR));
      next = next + 1 < ls.size() ? next + 1 : 1;
    };
  }
  else if (what == "cold_frames")
  {
    std::mt19937_64 scene_rng(7);
    for (int i = 0; i < 8; ++i)
    {
      const Pose p = renderer.randomPose(scene_rng, 0.5, 1.0, 45.0);
      cv::Mat l, r;
      renderer.render(p, renderer.randomExtras(p, scene_rng), 9000 + i, &l, &r);
      ls.push_back(degradeFrame(l, scene_rng, 2.0, 90));
      rs.push_back(degradeFrame(r, scene_rng, 2.0, 90));
    }
    est = makePoseEstimator(model, renderer.rig(), params);
    body = [&]
    {
      for (std::size_t i = 0; i < ls.size(); ++i)
      {
        est->reset();
        benchmark::DoNotOptimize(est->estimate(ls[i], rs[i], PixelOrder::BGR));
      }
    };
  }
  else
  {
    std::cerr << "bench: error: --workload '" << what
              << "': expected classify, fitness_generation, refine, tracked_frame or cold_frames" << std::endl;
    return tools::kBadInput;
  }
  sgp_counted_region(&body, count);
  std::printf("workload: %s x %d at %s\n", what.c_str(), count, simdLevelName(cpuSimdLevel()));
  return 0;
}

}  // namespace bench
}  // namespace stereo_ga_pose
