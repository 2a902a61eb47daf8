// The pluggable fitness backend: takes one frame's label images once (upload), then scores whole
// populations (evaluate) as integer counts. The genetic search never knows which backend runs.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/evaluation.h"

namespace stereo_ga_pose
{
class FitnessBackend
{
 public:
  virtual ~FitnessBackend() = default;
  virtual std::string name() const = 0;
  /// Called when the model or the calibration changes.
  virtual void configure(const EvaluationSetup& setup) = 0;
  /// Called once per frame with that frame's label images (left, right).
  virtual void upload(const LabelImage& left, const LabelImage& right) = 0;
  /// Scores every pose; `counts` is resized to poses.size().
  virtual void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) = 0;
};

/// The names `makeBackend` accepts.
std::vector<std::string> availableBackends();

/// Creates a backend by name: "cpu" (fast CPU path), "cpu_reference" (the yardstick). Throws ConfigError for an unknown
/// name, listing the known ones.
/// `threads` is for backends that use CPU threads (0 = all cores).
std::unique_ptr<FitnessBackend> makeBackend(const std::string& name, int threads = 0);

}  // namespace stereo_ga_pose
