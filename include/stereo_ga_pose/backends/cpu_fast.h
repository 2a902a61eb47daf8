// The fast CPU backend: the reference's geometry (shared projectTerm, so pixel coordinates are bit-identical)
// with a tight point loop: offsets in flat arrays, one bounds test per point, row-major label bytes.
#pragma once

#include <vector>

#include "stereo_ga_pose/core/fitness_backend.h"
#include "stereo_ga_pose/core/thread_pool.h"

namespace stereo_ga_pose
{
class CpuFastBackend : public FitnessBackend
{
 public:
  /// `threads`: workers for populations of at least kMinParallel (0 = all cores, 1 = this thread only).
  explicit CpuFastBackend(int threads = 0) : pool_(threads) {}
  /// Below this many poses a call stays on one thread: waking a worker costs 50-100 us on the 2-vCPU
  /// development VM (measured: 400 poses gained nothing, 4000 gained 1.34x), more than it saves.
  static constexpr std::size_t kMinParallel = 1024;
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
  ThreadPool pool_;
};

}  // namespace stereo_ga_pose
