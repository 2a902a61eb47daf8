// The pluggable fitness backend: takes one frame's label images once (upload), then scores whole
// populations (evaluate) as integer counts. The genetic search never knows which backend runs.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/evaluation.h"

namespace stereo_ga_pose
{
/// Timing of the last evaluate() of a device backend (bench, diagnostics).
struct DeviceTiming
{
  double transfer_ms = 0.0;  // poses in, counts out
  double compute_ms = 0.0;   // kernel
};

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

  /// Optional queries, answered by the backends that have something to say.
  /// Device backends: the last evaluate()'s transfer and kernel time; false where there is none.
  virtual bool deviceTiming(DeviceTiming* /*t*/) const { return false; }
  /// Why a backend switched to the CPU while running; empty while it runs as chosen.
  virtual std::string failure() const { return std::string(); }
  /// Whether it scores raw cameras (StereoRig::raw: each point through K and D); the device kernels project
  /// rectified cameras only, so the registry gives raw input to a backend that answers true.
  virtual bool projectsRawCameras() const { return false; }
};

}  // namespace stereo_ga_pose
