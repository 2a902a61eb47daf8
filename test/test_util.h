// Shared helpers of the core tests: the package's default model and a renderer-made rig.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/estimator_params.h"
#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

namespace stereo_ga_pose
{
inline std::string sourcePath(const std::string& rel) { return std::string(SGP_SOURCE_DIR) + "/" + rel; }

/// SGP_TEST_SHORT=1 (the sanitizer and no-device jobs): the slow accuracy tests run fewer frames. They still run every
/// code path; their statistical thresholds apply to the full run only.
inline bool testShort() { return std::getenv("SGP_TEST_SHORT") != nullptr; }

/// The defaults without ga.max_frame_ms: a wall-clock budget cuts hard frames short on a loaded or sanitized
/// machine, so tests with statistical thresholds or identities run unbudgeted (the budget has its own test).
inline EstimatorParams unbudgeted(EstimatorParams p = EstimatorParams())
{
  p.ga.max_frame_ms = 0.0;
  return p;
}

/// The angle between two poses' rotations, degrees.
inline double degBetween(const Pose& a, const Pose& b) { return rotationDistance(a.q, b.q) * 180.0 / M_PI; }

/// One cold estimate of (l, r), BGR, with ga.max_frame_ms = budget_ms on a clock that advances step_ms per reading:
/// a budget that cuts the search the same way on any machine.
inline PoseEstimate estimateOnSteppingClock(const ObjectModel& model, const StereoRig& rig, EstimatorParams params,
                                            double budget_ms, double step_ms, const cv::Mat& l, const cv::Mat& r)
{
  params.ga.max_frame_ms = budget_ms;
  const auto est = makePoseEstimator(model, rig, params);
  double now = 0.0;
  est->setClock([&now, step_ms] { return (now += step_ms) - step_ms; });
  return est->estimate(l, r, PixelOrder::BGR);
}

inline ObjectModel defaultModel() { return ObjectModel::loadFile(sourcePath("config/model_4ball.yaml")); }

/// Runs `f`, expects a T whose message contains every one of `parts`.
template <typename T, typename F>
void expectError(F f, const std::vector<std::string>& parts)
{
  try
  {
    f();
    ADD_FAILURE() << "no exception thrown";
  }
  catch (const T& e)
  {
    for (const std::string& p : parts)
    {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "message '" << e.what() << "' lacks '" << p << "'";
    }
  }
}
template <typename T, typename F>
void expectError(F f, std::initializer_list<const char*> parts)
{
  expectError<T>(f, std::vector<std::string>(parts.begin(), parts.end()));
}

/// Poses scattered about `truth`, group by group: {count, sigma} draws `count` poses with position noise
/// sigma (m) and vector-part noise sigma, e.g. near the optimum as late generations are, around it, and far
/// (partly or wholly off the image).
inline std::vector<Pose> posesAround(const Pose& truth, std::mt19937_64& rng,
                                     std::initializer_list<std::pair<int, double>> groups)
{
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<Pose> poses;
  for (const auto& g : groups)
  {
    for (int i = 0; i < g.first; ++i)
    {
      Pose p = truth;
      p.t += g.second * Eigen::Vector3d(N(rng), N(rng), N(rng));
      p.q = Pose::quaternionFromVectorPart(Pose::vectorPart(p.q) + g.second * Eigen::Vector3d(N(rng), N(rng), N(rng)));
      poses.push_back(p);
    }
  }
  return poses;
}

/// Scores `poses` with the fast CPU backend at every SIMD level this CPU has (a missing one is tested as the
/// level it falls back to) and expects the reference's counts for each; at least `min_scoring` poses must
/// score in the left camera, so the comparison is not between empty counts. `what` names the case.
inline void expectEverySimdLevelMatches(const EvaluationSetup& es, const LabelImage labels[2],
                                        const std::vector<Pose>& poses, const std::string& what, int min_scoring)
{
  for (SimdLevel k : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    CpuFastBackend be(1, k);
    if (be.kernel() != k)
    {
      std::printf("[   INFO   ] this CPU has no %s: %s tested in its place\n", simdLevelName(k),
                  simdLevelName(be.kernel()));
    }
    be.configure(es);
    be.upload(labels[0], labels[1]);
    std::vector<StereoCounts> got;
    be.evaluate(poses, got);
    int scoring = 0;
    for (std::size_t i = 0; i < poses.size(); ++i)
    {
      const StereoCounts want = countPose(es, labels, poses[i]);
      ASSERT_EQ(got[i], want) << what << " " << simdLevelName(k) << " pose " << i;
      scoring += want.cam[0].inner_hits > 0;
    }
    EXPECT_GT(scoring, min_scoring) << what;
  }
}

}  // namespace stereo_ga_pose
