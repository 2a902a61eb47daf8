// The one place that knows the fitness backends by name: a factory per backend of this build, `auto`, the
// CPU fallback wrapper around device backends, and the one-line reason for the choice. Device failures are
// normal (no board, no driver): they become a specific message and the CPU backend, never a crash.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/backend_options.h"
#include "stereo_ga_pose/core/fitness_backend.h"
#include "stereo_ga_pose/core/pose_estimator.h"

namespace stereo_ga_pose
{
struct BackendInfo
{
  std::string name;
  bool built = false;       // compiled into this build
  bool device = false;      // needs a driver or a board at run time (falls back to the CPU)
  std::string description;  // what it is, or why this build lacks it
};

/// Every backend name, in a fixed order, with whether this build has it (and why not). `auto` is not listed.
std::vector<BackendInfo> listBackends();
/// The names of the backends this build has that need no device (always usable): cpu, cpu_reference, hls_csim,
/// hls_ga_csim.
std::vector<std::string> hostBackends();

/// Default options for the backend `name`.
inline BackendOptions namedBackend(const std::string& name)
{
  BackendOptions o;
  o.name = name;
  return o;
}

/// Creates the backend exactly as named, without fallback; throws ConfigError for an unknown or unbuilt name
/// and BackendUnavailable when a device cannot start.
std::unique_ptr<FitnessBackend> makeBackend(const BackendOptions& o);

struct BackendChoice
{
  std::unique_ptr<FitnessBackend> backend;
  std::string reason;  // one line: what was chosen and why (logged once by the shells)
};

/// `opencl` and `xrt` fall back to the CPU backend when the device cannot start; `auto` tries XRT (when an
/// xclbin is given), then an OpenCL GPU or accelerator (never OpenCL on the CPU), then the CPU. Whatever
/// device is chosen is wrapped so that a failure while running switches to the CPU backend too.
/// Throws ConfigError for an unknown name.
BackendChoice selectBackend(const BackendOptions& o);

/// The shells' one call: the backend the parameters name (selectBackend) inside a PoseEstimator.
std::unique_ptr<PoseEstimator> makePoseEstimator(const ObjectModel& model, const StereoRig& rig,
                                                 const EstimatorParams& params);

}  // namespace stereo_ga_pose
