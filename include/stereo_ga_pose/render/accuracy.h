// Accuracy on rendered pairs: renders random poses with the renderer, estimates each, and summarizes the
// errors against ground truth. Shared by the `accuracy` tool, the bench and the tests.
#pragma once

#include <cstdint>
#include <vector>

#include "stereo_ga_pose/core/pose_estimator.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

namespace stereo_ga_pose
{
struct AccuracyOptions
{
  int pairs = 30;
  std::uint64_t seed = 7;
  double z_min = 0.5, z_max = 1.0;
  double max_angle_deg = 45.0;
  double success_translation_m = 0.010;
  double success_rotation_deg = 5.0;
  RenderOptions render;
};

struct FrameError
{
  double translation_m;
  double rotation_deg;
  bool valid;
  bool success;
  double ms;
  double fitness;        // of the estimate
  double truth_fitness;  // of the ground-truth pose: what the search could have reached
};

struct AccuracyReport
{
  std::vector<FrameError> frames;
  double success_rate = 0.0;
  double median_translation_m = 0.0;
  double median_rotation_deg = 0.0;
  double median_ms = 0.0;
};

FrameError compareToTruth(const PoseEstimate& e, const Pose& truth, const AccuracyOptions& o);
AccuracyReport measureAccuracy(const ObjectModel& model, const EstimatorParams& params, const AccuracyOptions& o);

}  // namespace stereo_ga_pose
