// Lens distortion of one camera (OpenCV's plumb_bob, rational_polynomial and equidistant models) on normalized
// image coordinates, in double for projection and as the float parameters the fitness kernels apply per point.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>

#include "stereo_ga_pose/core/camera_calibration.h"

namespace stereo_ga_pose
{
/// Lens distortion of one camera on normalized image coordinates (x = X/Z, y = Y/Z), OpenCV's models.
struct Distortion
{
  enum class Model
  {
    kNone,
    kPlumbBob,            // k1 k2 p1 p2 [k3]
    kRationalPolynomial,  // k1 k2 p1 p2 k3 k4 k5 k6
    kEquidistant          // k1 k2 k3 k4 (OpenCV fisheye)
  };
  Model model = Model::kNone;
  std::array<double, 8> k{};  // in the order above, zero-padded

  /// From a calibration's distortion_model and D; throws ConfigError naming `source` and the field.
  static Distortion fromCalibration(const CameraCalibration& c, const std::string& source);
  bool none() const;
  /// Distorted normalized coordinates of an ideal (pinhole) normalized point, in double.
  Eigen::Vector2d apply(const Eigen::Vector2d& xy) const;
  /// The inverse by Gauss-Newton; false where it does not converge (far outside the calibrated field).
  bool undistort(const Eigen::Vector2d& xy_distorted, Eigen::Vector2d* xy) const;
};

/// What the fitness kernels need to distort one evaluation point of a raw camera, in float: the same
/// operations in the same order in the reference and every kernel (evaluation.h: distortToPixel).
struct PointDistortion
{
  int model = 0;  // 0 polynomial (plumb_bob, rational_polynomial), 1 equidistant
  bool rational = false;
  float k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0;
  float fx = 0, skew = 0, fy = 0;
  float cu = 0, cv = 0;  // the principal point plus half a pixel, so that a point's floor is its nearest pixel
};
}  // namespace stereo_ga_pose
