// The YAML fuzz targets' one body: parse the input as a file named fuzz.yaml; anything but a ConfigError that
// names the file is a defect (a crash, a sanitizer report, another exception, or an error naming nothing).
#pragma once

#include <cstdint>
#include <string>

#include "stereo_ga_pose/core/errors.h"

template <typename Parse>
int fuzzYaml(const std::uint8_t* data, std::size_t size, Parse parse)
{
  try
  {
    parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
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
