// The stereo rig: both cameras' projection into their images, rectified (through the P matrices) or raw
// (through K, D and the right camera's pose), with the sphere silhouettes and the triangulation the search uses.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/camera_calibration.h"
#include "stereo_ga_pose/core/distortion.h"
#include "stereo_ga_pose/core/pose.h"

namespace stereo_ga_pose
{
/// A stereo pair; the frame of reference (the search frame) is the left camera's optical frame, or for
/// rectified input the left camera's rectified frame (rectification() turns it back into the camera frame).
class StereoRig
{
 public:
  StereoRig() = default;
  /// Rectified input: validates both calibrations and their agreement; projects through P. Throws ConfigError.
  StereoRig(const CameraCalibration& left, const CameraCalibration& right);
  /// Raw input: each camera projects through its K and D. The right camera's pose comes from `extrinsics`
  /// when given, else from the stereo calibration (R and P of both cameras). Throws ConfigError.
  static StereoRig raw(const CameraCalibration& left, const CameraCalibration& right,
                       const RigExtrinsics* extrinsics = nullptr);

  bool isRaw() const { return raw_; }
  const CameraCalibration& camera(int i) const { return cams_[i]; }
  /// Distance between the optical centres in metres (rectified: from the right P, P[0][3] = -fx * baseline).
  double baseline() const { return baseline_; }
  /// Optical centre of camera i in the search frame.
  const Eigen::Vector3d& centre(int i) const { return centres_[i]; }
  /// The pinhole intrinsics the search projects with: P's for rectified input, K's for raw.
  double fx(int i) const { return intrinsics_[i][0]; }
  double fy(int i) const { return intrinsics_[i][1]; }
  double cx(int i) const { return intrinsics_[i][2]; }
  double cy(int i) const { return intrinsics_[i][3]; }
  /// Rotation from the left camera's optical frame to the search frame (the left R for rectified input,
  /// identity for raw). A pose found in the search frame is reported as toCameraFrame(pose).
  const Eigen::Matrix3d& rectification() const { return rect_; }
  Pose toCameraFrame(const Pose& search_frame_pose) const;
  Pose fromCameraFrame(const Pose& camera_frame_pose) const;
  /// The right camera relative to the left camera's optical frame (raw: as given; rectified: from R and P).
  const RigExtrinsics& extrinsics() const { return extrinsics_; }

  /// Pixel coordinates (OpenCV convention) of a point in the search frame, distorted for raw input; `depth`
  /// receives the point's depth along camera i's optical axis.
  Eigen::Vector2d project(int i, const Eigen::Vector3d& p, double* depth = nullptr) const;

  /// Raw input: pixel coordinates of an ideal normalized point of camera i (its lens, then K), and back
  /// (false where the lens inverse does not converge).
  Eigen::Vector2d pixelFromNormalized(int i, const Eigen::Vector2d& ideal) const;
  bool normalizedFromPixel(int i, const Eigen::Vector2d& uv, Eigen::Vector2d* ideal) const;

  /// The disc a sphere of `radius` at `p` covers in camera i's projection plane, from its apparent angular
  /// size: r = s * R / sqrt(d^2 - R^2), d the distance to the optical centre. Rectified: the plane is the
  /// image (centre and radii in pixels); raw: the normalized plane before distortion (s = 1), whose points the
  /// kernels distort one by one. False when the camera is inside the sphere or it is not in front.
  bool sphereTerm(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* c, double* rx, double* ry) const;
  /// The same in pixels for both kinds of input (raw: the distorted centre, radii scaled by the local
  /// magnification of the lens): for refinement windows and drawing.
  bool projectSphere(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv, double* rx, double* ry) const;
  /// The pixel at the centre of a sphere's image. A sphere projects to an ellipse (a conic), not a disc, and its
  /// centre is not the projection of the sphere's centre: in camera i's frame, with the centre at c and radius R,
  /// the ellipse's centre in the normalized plane is (c_x, c_y) c_z / (c_z^2 - R^2), pushed away from the
  /// principal point by a factor 1 / (1 - R^2 / c_z^2). Raw input: the pixel centroid of the silhouette through
  /// the lens (a 16-sided polygon of its tangent rays). False when the camera is inside the sphere's depth
  /// (c_z <= R).
  bool silhouetteCentre(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv) const;
  /// Where sphereTerm's disc lives: the 3x4 matrix it applies to p (rectified: P; raw: [R_i | t_i]) and the
  /// radius scales (rectified: fx, fy of P; raw: 1).
  const std::array<double, 12>& termMatrix(int i) const { return term_[i]; }
  double termScale(int i, int axis) const { return term_scale_[i][axis]; }
  const PointDistortion& pointDistortion(int i) const { return point_distortion_[i]; }
  const Distortion& distortion(int i) const { return distortion_[i]; }

  /// Linear (DLT) triangulation of one point seen at pixels uv_left and uv_right (raw: undistorted first).
  Eigen::Vector3d triangulate(const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right) const;

 private:
  void finishRaw(const RigExtrinsics& e);
  std::array<CameraCalibration, 2> cams_;
  std::array<Eigen::Vector3d, 2> centres_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double baseline_ = 0.0;
  bool raw_ = false;
  Eigen::Matrix3d rect_ = Eigen::Matrix3d::Identity();
  RigExtrinsics extrinsics_;
  std::array<std::array<double, 4>, 2> intrinsics_{};
  std::array<std::array<double, 12>, 2> term_{};
  std::array<std::array<double, 2>, 2> term_scale_{};
  std::array<Distortion, 2> distortion_{};
  std::array<PointDistortion, 2> point_distortion_{};
};

}  // namespace stereo_ga_pose
