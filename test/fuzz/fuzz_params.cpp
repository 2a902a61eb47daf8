// Fuzz target: the parameter YAML (file or rosparam dump).
#include "fuzz_yaml.h"
#include "stereo_ga_pose/core/estimator_params.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  return fuzzYaml(data, size,
                  [](const std::string& text, const std::string& src)
                  { stereo_ga_pose::EstimatorParams::fromYamlString(text, src); });
}
