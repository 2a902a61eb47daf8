// Synthetic stereo renderer (ROS-free, OpenCV): ray-casts the model's shaded spheres over a textured,
// low-saturation background plane, with optional same-hue distractors, occluders, noise and light level.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "stereo_ga_pose/core/color.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
/// One camera of a calibrated (non-ideal) rig: its own K, plumb_bob D, and its rotation relative to the rig
/// (yaw about y: toe-in when the two turn towards each other; roll about z). The rig frame is x right, y
/// down, z forward; the right camera sits baseline_m along x.
struct RenderCamera
{
  double fx = 600.0, fy = 600.0, cx = 319.5, cy = 239.5;
  std::array<double, 5> D{};  // k1 k2 p1 p2 k3
  double yaw_deg = 0.0, pitch_deg = 0.0, roll_deg = 0.0;
};

struct RenderOptions
{
  int width = 640;
  int height = 480;
  double focal_px = 600.0;
  double baseline_m = 0.1;
  double light_level = 1.0;  // multiplies every radiance; 0.5 is a dim scene
  double noise_sigma = 2.0;  // Gaussian pixel noise, 8-bit units
  /// A camera's white balance: gains on red, green and blue applied before the noise (1, 1, 1: neutral;
  /// {1.15, 1, 0.8} a warm cast).
  std::array<double, 3> channel_gain{1.0, 1.0, 1.0};
  int distractors = 0;          // same-hue discs on the background plane
  int occluders = 0;            // grey boards between camera and object
  int hidden_balls = 0;         // boxes just in front of a ball that hide it in both views
  int poles = 0;                // thin poles just in front of the two balls closest in x (or y), each partly hidden
  double motion_blur_px = 0.0;  // horizontal motion blur: a box filter this long (pixels)
  /// The balls' diffuse shading under the directional light: 1 Lambertian, 0 flat (each ball one colour), between
  /// a blend. Flat balls separate what shading does to the measured outlines from what the geometry does.
  double shading = 1.0;
  double specular = 0.0;  // Blinn-Phong highlight on the balls (exponent 40) mixed towards white; 0: none
  int jpeg_quality = 0;   // 1-100: each image goes through a JPEG encode and decode (4:2:0 chroma); 0: none
  double background_depth_m = 2.5;
  double background_saturation = 0.12;  // kept under the model's min_saturation
  int supersample = 2;                  // rays per pixel side (anti-aliased rims)
  /// false: the ideal rectified pair above. true: `cameras` describe a real rig, the images are raw (as a
  /// driver gives them) and the calibrations carry K, D and the R, P a stereo calibration would give
  /// (cv::stereoRectify, CALIB_ZERO_DISPARITY, alpha 0).
  bool calibrated_rig = false;
  RenderCamera cameras[2];
  /// The verged rig of the accuracy checks: toe-in 1.2 and -0.8 degrees, 0.4 degrees roll, k1 about -0.28,
  /// fx != fy and off-centre principal points, 640x480; the scene (clutter, noise, light) taken from `scene`.
  static RenderOptions verged(const RenderOptions& scene);
  static RenderOptions verged();  // the default scene
};

struct SceneExtras
{
  struct Disc
  {
    Eigen::Vector3d center;
    double radius;
    double hue_deg;
  };
  struct Board
  {
    double z, x0, x1, y0, y1;
  };
  std::vector<Disc> distractors;
  std::vector<Board> occluders;
};

/// Several markers in one scene: one model holding every marker's spheres where `poses` put them (so it is
/// rendered at the identity pose), each colour class once.
ObjectModel sceneModel(const std::vector<ObjectModel>& models, const std::vector<Pose>& poses);

class StereoRenderer
{
 public:
  StereoRenderer(const ObjectModel& model, const RenderOptions& options);

  const CameraCalibration& left() const { return left_; }
  const CameraCalibration& right() const { return right_; }
  /// The true rig: for a calibrated rig the raw one (K, D, the true extrinsics), whose search frame is the
  /// left camera's optical frame, the frame of every pose here.
  const StereoRig& rig() const { return rig_; }
  /// For a calibrated rig, the rectified rig stereo_image_proc would give (the same calibrations, through P).
  StereoRig rectifiedRig() const { return StereoRig(left_, right_); }
  /// Rectifies raw images as stereo_image_proc does (initUndistortRectifyMap + bilinear remap).
  void rectify(const cv::Mat& raw_left, const cv::Mat& raw_right, cv::Mat* left, cv::Mat* right) const;

  /// Draws distractors and occluders for one frame around `pose` (deterministic in `rng`).
  SceneExtras randomExtras(const Pose& pose, std::mt19937_64& rng) const;
  /// Renders BGR8 images of the model at `pose`; `noise_seed` seeds the pixel noise.
  void render(const Pose& pose, const SceneExtras& extras, std::uint64_t noise_seed, cv::Mat* left,
              cv::Mat* right) const;

  /// A pose with z in [z_min, z_max], rotation up to `max_angle_deg` from facing the camera (identity), and
  /// every sphere at least `margin_radii` projected radii inside both images.
  Pose randomPose(std::mt19937_64& rng, double z_min, double z_max, double max_angle_deg,
                  double margin_radii = 2.0) const;
  /// A smooth moving sequence (`count` frames at `fps`) around a pose in view, as a hand would move it.
  std::vector<Pose> movingSequence(int count, double fps, std::uint64_t seed) const;
  bool inView(const Pose& pose, double margin_radii) const;
  /// One random pose per model (as randomPose), each in view and the markers apart in both images: no ball of one
  /// within `margin_radii` projected radii of the box around another's (boxes of balls grown by the same).
  std::vector<Pose> randomApartPoses(const std::vector<ObjectModel>& models, std::mt19937_64& rng, double z_min,
                                     double z_max, double max_angle_deg, double margin_radii = 2.0) const;
  /// Renders another model from now on (sceneModel's, for several markers); the cameras stay.
  void setModel(const ObjectModel& model);

 private:
  cv::Vec3b shade(int cam, const Eigen::Vector3d& d, const Pose& pose, const Eigen::Matrix3d& R,
                  const SceneExtras& extras) const;
  Eigen::Vector3d ray(int cam, int x, int y, int sx, int sy) const;
  bool inView(const ObjectModel& model, const Pose& pose, double margin_radii) const;
  Pose randomPose(const ObjectModel& model, std::mt19937_64& rng, double z_min, double z_max, double max_angle_deg,
                  double margin_radii) const;

  ObjectModel model_;
  RenderOptions opt_;
  CameraCalibration left_, right_;
  StereoRig rig_;
  std::vector<double> sphere_hue_;
  std::vector<Eigen::Vector3f> rays_[2];  // calibrated rig: per sample, the ray in the left frame (z = 1)
  cv::Mat map_x_[2], map_y_[2];           // calibrated rig: rectification maps
};

}  // namespace stereo_ga_pose
