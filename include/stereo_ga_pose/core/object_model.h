// The object to find: colour classes and coloured spheres fixed in the object frame, plus the sampling
// pattern of evaluation points. Loaded from the model YAML documented in docs/real-cameras.md.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/color.h"

namespace stereo_ga_pose
{
constexpr int kMaxColors = 8;  // one bit per colour in a LabelImage pixel

struct Sphere
{
  std::string name;
  int color = 0;  // index into ObjectModel::colors
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// Where evaluation points lie, as fractions of a sphere's projected radius. Inner points alternate
/// between the inner radii, outer points between the outer radii, at evenly spaced angles (outer ring
/// turned by half a step so inner and outer points do not line up). Two radii per area give the fitness
/// a wide basin (the far ring) and a sharp peak (the ring near the rim).
struct Sampling
{
  int inner_points = 24;
  int outer_points = 24;
  std::vector<double> inner_radii{0.45, 0.8};
  std::vector<double> outer_radii{1.25, 1.7};
};

struct ObjectModel
{
  std::string frame_id = "object";
  std::vector<ColorClass> colors;
  std::vector<Sphere> spheres;
  Sampling sampling;

  /// Throws ConfigError naming `source` and the field when the model is malformed.
  static ObjectModel fromYamlString(const std::string& yaml_text, const std::string& source = "<string>");
  static ObjectModel loadFile(const std::string& path);
  /// The model as YAML in the documented format; fromYamlString(toYaml()) gives this model back.
  std::string toYaml() const;
  /// Writes toYaml() to `path` after the line kSavedModelHeader + comment, atomically (a temporary file beside it,
  /// then rename). Refuses, with a ConfigError naming the file, a symlink, anything but a regular file, and an
  /// existing file that is not a model YAML this package wrote (its first line is not kSavedModelHeader).
  void saveFile(const std::string& path, const std::string& comment) const;
  /// The first line's start of every model file saveFile() writes: what lets it replace one.
  static constexpr const char* kSavedModelHeader = "# stereo_ga_pose model: ";

  int pointsPerCamera() const
  {
    return static_cast<int>(spheres.size()) * (sampling.inner_points + sampling.outer_points);
  }
};

}  // namespace stereo_ga_pose
