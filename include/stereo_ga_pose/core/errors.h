// Error types of the core: every bad configuration or input becomes one of these, with a message that
// names the file, field or input and says what was expected, so shells can report it verbatim.
#pragma once

#include <cstddef>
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

/// Which per-frame input an InputError is about, so a shell can name its topic or file without parsing text.
enum class Input
{
  Unknown,
  LeftImage,
  RightImage,
  LeftCalibration,
  RightCalibration,
  Extrinsics,  // the right camera's pose from tf (input raw, extrinsics tf)
};

/// A per-frame input is wrong (empty image, size mismatch, unsupported pixel format).
class InputError : public std::runtime_error
{
 public:
  explicit InputError(const std::string& what, Input culprit = Input::Unknown)
      : std::runtime_error(what), culprit_(culprit)
  {
  }
  Input culprit() const { return culprit_; }

 private:
  Input culprit_;
};

/// A device backend cannot start or run (no driver, no board, no kernel); the message says which step failed.
class BackendUnavailable : public std::runtime_error
{
 public:
  explicit BackendUnavailable(const std::string& what) : std::runtime_error(what) {}
};

/// A string that came from the input (a file, a message, a parameter), fit to be quoted in an error: at most
/// `max` characters, then a marker with its full length ("abc...[1000000 chars]"), so a crafted megabyte field
/// cannot flood a log line, an estimate's error or diagnostics.
inline std::string clipped(const std::string& s, std::size_t max = 64)
{
  if (s.size() <= max)
  {
    return s;
  }
  return s.substr(0, max) + "...[" + std::to_string(s.size()) + " chars]";
}

}  // namespace stereo_ga_pose
