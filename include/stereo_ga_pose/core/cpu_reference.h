// The CPU reference backend: scores each pose with the core's reference `countPose`, one point at a
// time. Plainly correct and the yardstick every other backend is compared against.
#pragma once

#include "stereo_ga_pose/core/fitness_backend.h"

namespace stereo_ga_pose
{
class CpuReferenceBackend : public FitnessBackend
{
 public:
  std::string name() const override { return "cpu_reference"; }
  void configure(const EvaluationSetup& setup) override { setup_ = setup; }
  void upload(const LabelImage& left, const LabelImage& right) override
  {
    labels_[0] = left;
    labels_[1] = right;
  }
  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override;
  bool projectsRawCameras() const override { return true; }

 private:
  EvaluationSetup setup_;
  LabelImage labels_[2];
};

}  // namespace stereo_ga_pose
