// Camera calibration (the camera_calibration YAML / CameraInfo content), lens distortion, and the stereo rig
// that projects points into both images: rectified (through the P matrices) or raw (through K, D and the pose).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/pose.h"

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

/// Where the right camera is relative to the left: p_right = R * p_left + t (OpenCV stereoCalibrate's R, T).
struct RigExtrinsics
{
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  /// From a YAML file {rotation: [9, row-major] or quaternion: [x, y, z, w], translation: [3]}; ConfigError.
  static RigExtrinsics loadYamlFile(const std::string& path);
  static RigExtrinsics fromYamlString(const std::string& text, const std::string& source);
};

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
