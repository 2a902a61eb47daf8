// The core's single entry point: a stereo frame in, a PoseEstimate out. Owns the classification, the
// fitness backend, the genetic search (cold or tracking) and the refinement; shells only convert.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stereo_ga_pose/backends/device_backends.h"
#include "stereo_ga_pose/core/fitness_backend.h"
#include "stereo_ga_pose/core/genetic_search.h"
#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/refinement.h"

namespace stereo_ga_pose
{
struct TrackingParams
{
  bool enabled = false;
  int generations = 8;              // per tracked frame
  double position_window_m = 0.04;  // search box half-width around the last estimate
  double rotation_window = 0.12;    // half-width for each of n1, n2, n3
};

struct EstimatorParams
{
  std::string backend = "cpu";
  int threads = 0;  // CPU threads for the fitness (0 = all cores); results do not depend on it
  OpenClOptions opencl;
  XrtOptions xrt;
  double min_fitness = 0.35;
  GaParams ga;
  SearchSpace::Mode search_mode = SearchSpace::Mode::Frustum;
  double z_min = 0.3, z_max = 1.5;
  double x_min = -1.0, x_max = 1.0, y_min = -1.0, y_max = 1.0;  // Box mode only, metres
  double n_max = 1.0;                                           // |n_i| <= n_max (1: any orientation)
  /// Coarse-to-fine levels of a cold search: label dilation in pixels per level, the generations split
  /// evenly between them, the population carried from level to level; the last level must be 0 (the
  /// paper's exact fitness). {0} is the paper's single level.
  std::vector<int> dilation_px{12, 4, 0};
  TrackingParams tracking;
  RefineParams refine;

  static EstimatorParams paperPreset();
  /// Parses the parameter YAML shared with the ROS node (see config/stereo_ga_pose.yaml); keys left out
  /// keep their defaults (or the preset's). Throws ConfigError naming the file and key.
  static EstimatorParams fromYamlString(const std::string& text, const std::string& source = "<string>");
  static EstimatorParams loadFile(const std::string& path);
  void validate(const std::string& source) const;
};

struct StageTiming
{
  double classify_ms = 0.0;
  double search_ms = 0.0;
  double refine_ms = 0.0;
  double total_ms = 0.0;
};

struct PoseEstimate
{
  Pose pose;                         // T_camera_object, left optical frame
  double fitness = -1.0;             // paper Eq. 3 at `pose`
  bool valid = false;                // fitness >= min_fitness
  bool tracked = false;              // this frame ran the tracking search
  bool refined = false;              // the centroid refinement was applied
  double classified_fraction = 1.0;  // share of image pixels classified (below 1 with the tracking ROI)
  int generations = 0;
  StereoCounts counts;
  StageTiming timing;
  std::string backend;
  /// Covariance of (x, y, z, rotation about x, y, z) in the left optical frame (m^2, rad^2). Refined poses:
  /// propagated from 0.15 px of centroid error through the triangulation and the rigid fit; otherwise the
  /// spread of the final population's best individuals plus a quarter-pixel floor (see README).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
};

class PoseEstimator
{
 public:
  /// `backend` may be null: then params.backend names one. Throws ConfigError.
  PoseEstimator(const ObjectModel& model, const StereoRig& rig, const EstimatorParams& params,
                std::unique_ptr<FitnessBackend> backend = nullptr);

  /// Classifies both images and estimates. Throws InputError for empty images, wrong types or sizes
  /// that differ from the calibration.
  PoseEstimate estimate(const cv::Mat& left, const cv::Mat& right, PixelOrder order);
  PoseEstimate estimateFromLabels(const LabelImage& left, const LabelImage& right);

  /// Forgets the tracked population and restarts the random stream (same results as a new estimator).
  void reset();
  void setRig(const StereoRig& rig);

  const ObjectModel& model() const { return model_; }
  const StereoRig& rig() const { return rig_; }
  const EstimatorParams& params() const { return params_; }
  const EvaluationSetup& setup() const { return setup_; }
  FitnessBackend& backend() { return *backend_; }
  /// Which backend runs and why (one line, for logs and diagnostics); says so when a device failed.
  std::string backendReason() const;
  /// The search space of a cold start for the current rig and parameters.
  SearchSpace coldSpace() const;
  /// An upper bound of the fitness any pose can reach on these labels: only the inner points of spheres
  /// whose colour appears in an image can score there. Below min_fitness, a cold search does not restart.
  double fitnessBound(const LabelImage& left, const LabelImage& right) const;

 private:
  void checkImage(const cv::Mat& img, int cam) const;
  Eigen::Matrix<double, 6, 6> covariance(const Pose& estimate) const;
  Eigen::Matrix<double, 6, 6> refinedCovariance(const Pose& estimate) const;
  /// The image region a tracked search can touch in camera `cam` (see README, "Tracking ROI"); the whole
  /// image when it cannot be bounded.
  cv::Rect trackingRegion(int cam) const;
  /// Refines a search result (when enabled) and keeps the refinement unless it loses fitness.
  PoseEstimate finishCandidate(const GeneticSearch::Result& r, const LabelImage& left, const LabelImage& right,
                               double* refine_ms);

  ObjectModel model_;
  LabelClassifier classifier_;
  StereoRig rig_;
  EstimatorParams params_;
  EvaluationSetup setup_;
  std::unique_ptr<FitnessBackend> backend_;
  std::string backend_reason_;
  std::unique_ptr<GeneticSearch> search_;
  bool have_track_ = false;
  Pose last_pose_;
};

}  // namespace stereo_ga_pose
