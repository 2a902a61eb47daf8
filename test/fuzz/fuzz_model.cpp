// Fuzz target: the object model YAML.
#include "fuzz_yaml.h"
#include "stereo_ga_pose/core/object_model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  return fuzzYaml(data, size,
                  [](const std::string& text, const std::string& src)
                  { stereo_ga_pose::ObjectModel::fromYamlString(text, src); });
}
