#include "stereo_ga_pose/core/fitness_backend.h"

#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/cpu_reference.h"
#include "stereo_ga_pose/backends/hls_csim.h"
#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
std::vector<std::string> availableBackends() { return {"cpu", "cpu_reference", "hls_csim"}; }

std::unique_ptr<FitnessBackend> makeBackend(const std::string& name, int threads)
{
  if (name == "cpu")
  {
    return std::make_unique<CpuFastBackend>(threads);
  }
  if (name == "cpu_reference")
  {
    return std::make_unique<CpuReferenceBackend>();
  }
  if (name == "hls_csim")
  {
    return std::make_unique<HlsCsimBackend>();
  }
  std::string known;
  for (const auto& n : availableBackends())
  {
    known += (known.empty() ? "" : ", ") + n;
  }
  throw ConfigError("backend '" + name + "' is not known; available: " + known + ", opencl, xrt, auto");
}

}  // namespace stereo_ga_pose
