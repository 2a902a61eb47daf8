// The fast CPU backend: the reference's geometry (shared projectTerm, so pixel coordinates are bit-identical)
// with a tight point loop: offsets in flat arrays, one bounds test per point, row-major label bytes.
#pragma once

#include <vector>

#include "stereo_ga_pose/core/fitness_backend.h"

namespace stereo_ga_pose
{
class CpuFastBackend : public FitnessBackend
{
 public:
  std::string name() const override { return "cpu"; }
  void configure(const EvaluationSetup& setup) override;
  void upload(const LabelImage& left, const LabelImage& right) override;
  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override;

  /// Counts of one pose, as `evaluate` computes them.
  StereoCounts countOne(const Pose& pose) const;

 private:
  EvaluationSetup setup_;
  std::vector<double> in_x_, in_y_, out_x_, out_y_;
  double max_ox_ = 0.0, max_oy_ = 0.0;  // largest |offset| of any point, for the in-image shortcut
  cv::Mat labels_[2];                   // continuous CV_8UC1
};

}  // namespace stereo_ga_pose
