#include "stereo_ga_pose/backends/hls_csim.h"

#include "sgp_fitness.h"
#include "stereo_ga_pose/backends/device_buffers.h"

namespace stereo_ga_pose
{
void HlsCsimBackend::configure(const EvaluationSetup& setup)
{
  setup_ = setup;
  config_ = device_buffers::packConfig(setup);
}

void HlsCsimBackend::upload(const LabelImage& left, const LabelImage& right)
{
  labels_ = device_buffers::packLabels(setup_, left, right);
  labels_dirty_ = true;
}

void HlsCsimBackend::evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts)
{
  counts.clear();
  const std::size_t chunk = static_cast<std::size_t>(device_buffers::maxPopulation());
  for (std::size_t b = 0; b < poses.size(); b += chunk)
  {
    const std::vector<Pose> part(poses.begin() + b, poses.begin() + std::min(poses.size(), b + chunk));
    device_buffers::packPoses(part, poses_);
    counts_.assign(part.size() * SGP_COUNTS_SIZE, 0);
    sgp_fitness(config_.data(), labels_.data(), poses_.data(), counts_.data(), static_cast<int>(part.size()),
                labels_dirty_ ? 1 : 0);
    labels_dirty_ = false;
    std::vector<StereoCounts> c;
    device_buffers::unpackCounts(counts_, setup_, c);
    counts.insert(counts.end(), c.begin(), c.end());
  }
}

}  // namespace stereo_ga_pose
