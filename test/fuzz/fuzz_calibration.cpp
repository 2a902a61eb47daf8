// Fuzz target: the camera calibration YAML. Anything but a ConfigError naming the source is a defect.
#include <cstdint>
#include <string>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/stereo_rig.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  try
  {
    stereo_ga_pose::CameraCalibration::fromYamlString(std::string(reinterpret_cast<const char*>(data), size),
                                                      "fuzz.yaml");
  }
  catch (const stereo_ga_pose::ConfigError& e)
  {
    if (std::string(e.what()).find("fuzz.yaml") == std::string::npos)
    {
      __builtin_trap();  // an error that names no file
    }
  }
  return 0;
}
