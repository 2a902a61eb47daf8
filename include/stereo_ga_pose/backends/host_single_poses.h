// A device GA scores single poses (the refinement's check after a search) on the host CPU backend: the same
// counts (every backend is bit-identical), without a host<->device round trip for one pose. Wraps a device
// GA backend; the host copy of the labels follows every upload and every GA request's last level.
#pragma once

#include <utility>
#include <vector>

#include "stereo_ga_pose/backends/cpu_fast.h"

namespace stereo_ga_pose
{
template <class Device>
class HostScoresSinglePoses : public Device
{
 public:
  template <typename... Args>
  explicit HostScoresSinglePoses(Args&&... args) : Device(std::forward<Args>(args)...), cpu_(1)
  {
  }
  void configure(const EvaluationSetup& setup) override
  {
    Device::configure(setup);
    cpu_.configure(setup);
  }
  void upload(const LabelImage& left, const LabelImage& right) override
  {
    Device::upload(left, right);
    cpu_.upload(left, right);
  }
  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override
  {
    if (poses.size() <= kHostPoses)
    {
      cpu_.evaluate(poses, counts);
      return;
    }
    Device::evaluate(poses, counts);
  }
  bool runGeneticSearch(const GaRequest& request, GaOutcome* outcome) override
  {
    if (!Device::runGeneticSearch(request, outcome))
    {
      return false;
    }
    cpu_.upload(*request.levels.back().left, *request.levels.back().right);  // what the device made current
    return true;
  }

 private:
  static constexpr std::size_t kHostPoses = 4;
  CpuFastBackend cpu_;
};

}  // namespace stereo_ga_pose
