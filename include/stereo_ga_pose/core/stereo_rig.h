// Camera calibration (the camera_calibration YAML / CameraInfo content) and the rectified stereo rig that
// projects points given in the left camera's optical frame into both images through their P matrices.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace stereo_ga_pose
{
/// One camera as sensor_msgs/CameraInfo describes it. Only P (and the size) are used for projection: the
/// images are expected to be rectified, as stereo_image_proc's image_rect_color are.
struct CameraCalibration
{
  static constexpr int kMaxImageSide = 16384;  // larger is a typo or a crafted input
  std::string camera_name;
  int width = 0;
  int height = 0;
  std::array<double, 9> K{};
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
  /// not finite, or the size is not positive.
  void validate(const std::string& source) const;

  double fx() const { return P[0]; }
  double fy() const { return P[5]; }
  double cx() const { return P[2]; }
  double cy() const { return P[6]; }
};

/// A rectified stereo pair; frame of reference is the left camera's (rectified) optical frame.
class StereoRig
{
 public:
  StereoRig() = default;
  /// Validates both calibrations and their agreement; throws ConfigError.
  StereoRig(const CameraCalibration& left, const CameraCalibration& right);

  const CameraCalibration& camera(int i) const { return cams_[i]; }
  /// Baseline in metres from the right P: P[0][3] = -fx * baseline.
  double baseline() const { return baseline_; }
  /// Optical centre of camera i in the left frame.
  const Eigen::Vector3d& centre(int i) const { return centres_[i]; }

  /// Pixel coordinates (OpenCV convention) of a point in the left frame; `depth` receives the point's
  /// depth along camera i's optical axis (the third homogeneous coordinate).
  Eigen::Vector2d project(int i, const Eigen::Vector3d& p_left, double* depth = nullptr) const;

  /// Projected radius in pixels (x and y) of a sphere of `radius` centred at `p_left`, from its apparent
  /// angular size: r = f * tan(asin(R / d)) = f * R / sqrt(d^2 - R^2), d the distance to the optical centre.
  /// Returns false when the camera is inside the sphere or the centre is not in front of the camera.
  bool projectSphere(int i, const Eigen::Vector3d& p_left, double radius, Eigen::Vector2d* uv, double* rx,
                     double* ry) const;

  /// Linear (DLT) triangulation of one point seen at uv_left and uv_right.
  Eigen::Vector3d triangulate(const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right) const;

 private:
  std::array<CameraCalibration, 2> cams_;
  std::array<Eigen::Vector3d, 2> centres_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double baseline_ = 0.0;
};

}  // namespace stereo_ga_pose
