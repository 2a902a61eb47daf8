// Error types of the core: every bad configuration or input becomes one of these, with a message that
// names the file, field or input and says what was expected, so shells can report it verbatim.
#pragma once

#include <stdexcept>
#include <string>

namespace stereo_ga_pose
{
/// A configuration file or parameter is wrong (model YAML, calibration, parameter YAML).
class ConfigError : public std::runtime_error
{
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
};

/// A per-frame input is wrong (empty image, size mismatch, unsupported pixel format).
class InputError : public std::runtime_error
{
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace stereo_ga_pose
