// Small helpers that read typed YAML fields and turn yaml-cpp's terse exceptions into ConfigErrors that
// name the file, the field path and what was expected. Private to the core's sources.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace yaml_util
{
/// Parses `text`; throws ConfigError naming `source` for invalid YAML, keys that are not plain names and
/// duplicate keys.
YAML::Node parse(const std::string& text, const std::string& source);

/// Model, calibration and parameter files are small: anything larger is refused, naming the file.
constexpr long kMaxFileBytes = 1 << 20;

/// The text of a regular file of at most kMaxFileBytes; throws ConfigError naming `what` and `path`.
std::string readFile(const std::string& path, const std::string& what);

inline YAML::Node require(const YAML::Node& node, const std::string& key, const std::string& source,
                          const std::string& path)
{
  if (!node.IsMap() || !node[key])
  {
    throw ConfigError(source + ": missing field '" + path + key + "'");
  }
  return node[key];
}

template <typename T>
T as(const YAML::Node& node, const std::string& source, const std::string& field, const char* expected)
{
  try
  {
    if (!node.IsScalar())
    {
      throw YAML::Exception(YAML::Mark::null_mark(), "not a scalar");
    }
    return node.as<T>();
  }
  catch (const YAML::Exception&)
  {
    throw ConfigError(source + ": field '" + field + "' must be " + expected);
  }
}

inline double asFinite(const YAML::Node& node, const std::string& source, const std::string& field)
{
  const double v = as<double>(node, source, field, "a number");
  if (!std::isfinite(v))
  {
    throw ConfigError(source + ": field '" + field + "' must be finite, got " + node.Scalar());
  }
  return v;
}

inline std::vector<double> numbers(const YAML::Node& node, const std::string& source, const std::string& field,
                                   std::size_t expected_size)
{
  if (!node.IsSequence())
  {
    throw ConfigError(source + ": field '" + field + "' must be a list of " + std::to_string(expected_size) +
                      " numbers");
  }
  if (expected_size != 0 && node.size() != expected_size)
  {
    throw ConfigError(source + ": field '" + field + "' must have " + std::to_string(expected_size) + " numbers, got " +
                      std::to_string(node.size()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i)
  {
    out.push_back(asFinite(node[i], source, field + "[" + std::to_string(i) + "]"));
  }
  return out;
}

}  // namespace yaml_util
}  // namespace stereo_ga_pose
