// Fuzz target: the camera calibration YAML.
#include "fuzz_yaml.h"
#include "stereo_ga_pose/core/stereo_rig.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  return fuzzYaml(data, size,
                  [](const std::string& text, const std::string& src)
                  { stereo_ga_pose::CameraCalibration::fromYamlString(text, src); });
}
