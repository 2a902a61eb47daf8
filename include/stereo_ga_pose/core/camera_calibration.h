// One camera's calibration as sensor_msgs/CameraInfo and the camera_calibration YAML carry it, and the left-to-right
// extrinsics of a rig: parsing, writing and validation, every error naming its file (or topic) and field.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace stereo_ga_pose
{
/// One camera as sensor_msgs/CameraInfo describes it. Rectified input projects through P; raw input through K
/// and D (distortion_model plumb_bob, rational_polynomial or equidistant, as image_geometry and OpenCV).
struct CameraCalibration
{
  static constexpr int kMaxImageSide = 16384;  // larger is a typo or a crafted input
  std::string camera_name;
  int width = 0;
  int height = 0;
  std::array<double, 9> K{};
  std::string distortion_model = "plumb_bob";
  std::vector<double> D;
  std::array<double, 9> R{};
  std::array<double, 12> P{};
  bool has_P = false;

  /// Parses a camera_calibration YAML file; throws ConfigError naming the file and field.
  static CameraCalibration loadYamlFile(const std::string& path);
  static CameraCalibration fromYamlString(const std::string& text, const std::string& source = "<string>");
  /// Writes the camera_calibration YAML format (used by the renderer).
  std::string toYamlString() const;

  /// Throws ConfigError (prefixed with `source`) when P is missing, fx/fy are not positive, any entry is
  /// not finite, the size is not positive, the distortion model is unknown or D has the wrong length for it,
  /// R is not a rotation, or P's focal lengths disagree with K's (more than a factor 1.5 apart).
  void validate(const std::string& source) const;
  /// The same, and K must be a usable camera matrix: what raw input projects through.
  void validateRaw(const std::string& source) const;

  double fx() const { return P[0]; }
  double fy() const { return P[5]; }
  double cx() const { return P[2]; }
  double cy() const { return P[6]; }
};

/// Where the right camera is relative to the left: p_right = R * p_left + t (OpenCV stereoCalibrate's R, T).
struct RigExtrinsics
{
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  /// From a YAML file {rotation: [9, row-major] or quaternion: [x, y, z, w], translation: [3]}; ConfigError.
  static RigExtrinsics loadYamlFile(const std::string& path);
  static RigExtrinsics fromYamlString(const std::string& text, const std::string& source);
};

}  // namespace stereo_ga_pose
