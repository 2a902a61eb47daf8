// The one parameter schema: for every setting its YAML/rosparam path, type, range, description, its
// dynamic_reconfigure name and whether a live change needs a new estimator. The loader, validation, the
// table in docs/parameters.md and the reconfigure check all read this table; defaults come from EstimatorParams'
// initializers.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/estimator_params.h"

namespace YAML
{
class Node;
}

namespace stereo_ga_pose
{
struct ParamSpec
{
  std::string path;             // dotted YAML path, e.g. "ga.population" (rosparam: ~ga/population)
  std::string type;             // bool | int | double | string | range | int list
  double min = 0.0, max = 0.0;  // inclusive bounds of numbers (every element of a range or list); for int/double
  bool bounded = false;
  std::vector<std::string> choices;  // strings: the accepted values (empty: any)
  std::string description;
  std::string reconfigure;  // dynamic_reconfigure name (never a YAML map's name); empty: not live
  bool node_only = false;   // read by the ROS node only
  bool rebuilds = true;     // a live change needs a new estimator (the tracked population restarts)
  std::function<void(EstimatorParams&, const YAML::Node&, const std::string& src)> read;
  std::function<std::string(const EstimatorParams&)> show;             // the value as YAML flow text
  std::function<std::vector<double>(const EstimatorParams&)> numbers;  // the values the bounds apply to
};

const std::vector<ParamSpec>& parameterSchema();
/// The spec at `path`; throws std::out_of_range for an unknown path.
const ParamSpec& paramSpec(const std::string& path);

/// Throws ConfigError (prefixed by `src`) for the first value of `p` outside its schema bounds, among the
/// parameters whose path starts with `prefix` ("" = all).
void checkSchemaBounds(const EstimatorParams& p, const std::string& src, const std::string& prefix = "");

/// Top-level keys that older versions' dynamic_reconfigure wrote into the node's namespace, with the name
/// that replaced each (CHANGELOG.rst, 0.2.0). The loader refuses them with that message.
struct RenamedParam
{
  std::string old_name, new_path, new_reconfigure;
};
const std::vector<RenamedParam>& renamedParameters();

/// The parameter table of docs/parameters.md (markdown), generated from the schema and the defaults.
std::string parameterTableMarkdown();

}  // namespace stereo_ga_pose
