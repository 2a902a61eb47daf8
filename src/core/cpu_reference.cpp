#include "stereo_ga_pose/core/cpu_reference.h"

namespace stereo_ga_pose
{
void CpuReferenceBackend::evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts)
{
  counts.resize(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i)
  {
    counts[i] = countPose(setup_, labels_, poses[i]);
  }
}

}  // namespace stereo_ga_pose
