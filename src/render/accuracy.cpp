#include "stereo_ga_pose/render/accuracy.h"

#include <algorithm>

#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/statistics.h"

namespace stereo_ga_pose
{
FrameError compareToTruth(const PoseEstimate& e, const Pose& truth, const AccuracyOptions& o)
{
  FrameError f;
  f.translation_m = (e.pose.t - truth.t).norm();
  f.rotation_deg = rotationDistance(e.pose.q, truth.q) * 180.0 / M_PI;
  f.valid = e.valid;
  f.success = e.valid && f.translation_m <= o.success_translation_m && f.rotation_deg <= o.success_rotation_deg;
  f.ms = e.timing.total_ms;
  return f;
}

AccuracyReport measureAccuracy(const ObjectModel& model, const EstimatorParams& params, const AccuracyOptions& o)
{
  StereoRenderer renderer(model, o.render);
  const std::unique_ptr<PoseEstimator> est = makePoseEstimator(model, renderer.rig(), params);
  PoseEstimator& estimator = *est;
  std::mt19937_64 rng(o.seed);
  AccuracyReport rep;
  std::vector<double> te, re, ms;
  int ok = 0;
  for (int i = 0; i < o.pairs; ++i)
  {
    const Pose truth = renderer.randomPose(rng, o.z_min, o.z_max, o.max_angle_deg);
    cv::Mat l, r;
    renderer.render(truth, renderer.randomExtras(truth, rng), o.seed * 1000 + i, &l, &r);
    estimator.reset();
    const PoseEstimate e = estimator.estimate(l, r, PixelOrder::BGR);
    FrameError f = compareToTruth(e, truth, o);
    f.fitness = e.fitness;
    const LabelImage labels[2] = {classify(l, PixelOrder::BGR, model.colors),
                                  classify(r, PixelOrder::BGR, model.colors)};
    f.truth_fitness = fitnessFromCounts(countPose(estimator.setup(), labels, truth));
    rep.frames.push_back(f);
    te.push_back(f.translation_m);
    re.push_back(f.rotation_deg);
    ms.push_back(f.ms);
    ok += f.success;
  }
  rep.success_rate = o.pairs > 0 ? static_cast<double>(ok) / o.pairs : 0.0;
  rep.median_translation_m = median(te);
  rep.median_rotation_deg = median(re);
  rep.median_ms = median(ms);
  return rep;
}

}  // namespace stereo_ga_pose
