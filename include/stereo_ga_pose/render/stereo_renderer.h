// Synthetic stereo renderer (ROS-free, OpenCV): ray-casts the model's shaded spheres over a textured,
// low-saturation background plane, with optional same-hue distractors, occluders, noise and light level.
#pragma once

#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
struct RenderOptions
{
  int width = 640;
  int height = 480;
  double focal_px = 600.0;
  double baseline_m = 0.1;
  double light_level = 1.0;  // multiplies every radiance; 0.5 is a dim scene
  double noise_sigma = 2.0;  // Gaussian pixel noise, 8-bit units
  int distractors = 0;       // same-hue discs on the background plane
  int occluders = 0;         // grey boards between camera and object
  double background_depth_m = 2.5;
  double background_saturation = 0.12;  // kept under the model's min_saturation
  int supersample = 2;                  // rays per pixel side (anti-aliased rims)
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

class StereoRenderer
{
 public:
  StereoRenderer(const ObjectModel& model, const RenderOptions& options);

  const CameraCalibration& left() const { return left_; }
  const CameraCalibration& right() const { return right_; }
  const StereoRig& rig() const { return rig_; }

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

 private:
  cv::Vec3b shade(int cam, double u, double v, const Pose& pose, const Eigen::Matrix3d& R,
                  const SceneExtras& extras) const;

  ObjectModel model_;
  RenderOptions opt_;
  CameraCalibration left_, right_;
  StereoRig rig_;
  std::vector<double> sphere_hue_;
};

/// HSV (degrees, [0,1], [0,1]) to 8-bit BGR.
cv::Vec3b bgrFromHsv(double h_deg, double s, double v);

}  // namespace stereo_ga_pose
