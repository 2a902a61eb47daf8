// The core's single entry point: a stereo frame in, a PoseEstimate out. It orchestrates the parts, each in
// its own file: classification (label_image), the cold or tracking search (search_strategy), the tracking
// ROI (tracking_roi) and the uncertainty (uncertainty). It is given its fitness backend; shells get one from
// the registry (backends/registry.h: makePoseEstimator).
#pragma once

#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/color_adaptation.h"
#include "stereo_ga_pose/core/estimator_params.h"
#include "stereo_ga_pose/core/fitness_backend.h"
#include "stereo_ga_pose/core/genetic_search.h"
#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/search_strategy.h"
#include "stereo_ga_pose/core/uncertainty.h"

namespace stereo_ga_pose
{
struct StageTiming
{
  double classify_ms = 0.0;
  double search_ms = 0.0;
  double refine_ms = 0.0;
  double total_ms = 0.0;
};

struct PoseEstimate
{
  Pose pose;  // T_camera_object, left optical frame
  /// The same pose in the search frame (the left rectified frame for rectified input; `pose` itself for raw):
  /// what the search and the refinement found, for code that samples the images at it (colour calibration).
  Pose search_pose;
  double fitness = -1.0;             // paper Eq. 3 at `pose`
  bool valid = false;                // fitness >= min_fitness, or part hidden (occlusion.*)
  bool tracked = false;              // this frame ran the tracking search
  bool refined = false;              // the centroid refinement was applied
  int spheres_refined = 0;           // refined: the spheres the fit kept
  int spheres_seen = 0;              // spheres seen in both images at `pose` (occlusion.min_inner_share, ...)
  double classified_fraction = 1.0;  // share of image pixels classified (below 1 with the tracking ROI)
  int generations = 0;
  int attempts = 0;         // cold: runs from a fresh population; tracked: 1
  int seeds = 0;            // cold: poses from the colour blobs in the first population (search.blob_seeds)
  bool from_blobs = false;  // the pose is a blob pose, refined, that the GA's first attempt did not beat
  /// Several models (MultiPoseEstimator): this model's first pose used a ball a better model's pose had claimed,
  /// and this is the cold search again without the claimed pixels.
  bool excluded = false;
  double hue_shift_deg = 0.0;  // colors.adapt: the largest turn of a hue window from the model's, after this frame
  StopReason stop = StopReason::Generations;  // why the search ended (stopReasonName: the JSON's `stop`)
  StereoCounts counts;
  StageTiming timing;
  std::string backend;
  /// Covariance of (x, y, z, rotation about x, y, z) in the left optical frame (m^2, rad^2); see uncertainty.h.
  PoseCovariance covariance = PoseCovariance::Identity();
  /// With FrameOptions::evaluation_points: every evaluation point of `pose` in both cameras, as scored (the
  /// debug overlay draws these).
  std::vector<EvaluationPoint> points;
};

struct FrameOptions
{
  bool evaluation_points = false;
};

/// Classifies camera `cam`'s image inside `regions` after checking it against the rig's calibration; throws
/// InputError naming the camera (empty, wrong size or type). `views` and `view_images` as for
/// LabelClassifier::classify.
LabelImage classifyCameraImage(const LabelClassifier& classifier, const StereoRig& rig, const cv::Mat& img,
                               PixelOrder order, int cam, const std::vector<cv::Rect>& regions,
                               const std::vector<const LabelView*>& views = {},
                               std::vector<LabelImage>* view_images = nullptr);

class PoseEstimator
{
 public:
  /// `backend` must not be null; `backend_reason` says why it was chosen (logged by the shells).
  /// Throws ConfigError.
  PoseEstimator(const ObjectModel& model, const StereoRig& rig, const EstimatorParams& params,
                std::unique_ptr<FitnessBackend> backend, std::string backend_reason = std::string());

  /// Classifies both images and estimates. Throws InputError (with the culprit camera) for empty images,
  /// wrong types or sizes that differ from the calibration.
  PoseEstimate estimate(const cv::Mat& left, const cv::Mat& right, PixelOrder order, const FrameOptions& opt = {});
  /// From labels classified elsewhere, refined by the blobs' centroids (no colour images to read edges off).
  PoseEstimate estimateFromLabels(const LabelImage& left, const LabelImage& right, const FrameOptions& opt = {});
  /// From a frame classified elsewhere: its labels, and its colour images where it has them (same size, 8-bit,
  /// 3 or 4 channels), off which the refinement reads the outlines' sub-pixel edges, as estimate() does. The
  /// estimator gives the labels their identity.
  PoseEstimate estimateFrame(StereoFrame frame, const FrameOptions& opt = {});

  /// Forgets the tracked population and restarts the random stream (same results as a new estimator).
  void reset();
  /// Forgets only the tracked pose: the next frame runs the cold search (the random stream goes on).
  void dropTrack() { have_track_ = false; }
  /// The region of camera `cam` the next estimate() classifies: the tracking window around the last pose while
  /// tracking, else the whole image. A shell that classifies for several estimators classifies each one's region.
  cv::Rect classificationRegion(int cam) const;
  /// A new calibration; keep_track keeps the tracked pose (a turning head whose extrinsics follow tf).
  void setRig(const StereoRig& rig, bool keep_track = false);
  /// Settings that need no new search (see the schema's `rebuilds`): applied from the next frame on.
  void setMinFitness(double min_fitness);
  void setFrameBudget(double max_frame_ms);
  /// The clock ga.max_frame_ms is measured on, in milliseconds (default: std::chrono::steady_clock). Tests give
  /// one that advances by a fixed step per reading, so that a budget cuts a search the same way on any machine.
  void setClock(std::function<double()> now_ms);

  const ObjectModel& model() const { return model_; }
  /// The colour classes the images are classified with: the model's, or turned by colors.adapt.
  const std::vector<ColorClass>& colorsInUse() const { return adapter_.colors(); }
  const StereoRig& rig() const { return rig_; }
  const EstimatorParams& params() const { return params_; }
  const EvaluationSetup& setup() const { return setup_; }
  FitnessBackend& backend() { return *backend_; }
  const FitnessBackend& backend() const { return *backend_; }
  /// Which backend runs and why (one line, for logs and diagnostics); says so when a device failed.
  std::string backendReason() const;
  /// The search space of a cold start for the current rig and parameters.
  SearchSpace coldSpace() const;

 private:
  LabelImage classifyCamera(const cv::Mat& img, PixelOrder order, int cam, const cv::Rect& roi) const;
  PoseEstimate search(const StereoFrame& frame, const FrameOptions& opt, double frame_start_ms);

  ObjectModel model_;
  LabelClassifier classifier_;
  StereoRig rig_;
  EstimatorParams params_;
  EvaluationSetup setup_;
  std::unique_ptr<FitnessBackend> backend_;
  std::string backend_reason_;
  std::unique_ptr<LabelledScorer> scorer_;
  std::unique_ptr<GeneticSearch> search_;
  /// colors.adapt, after a frame: follow the balls' hue at the search-frame pose, or reset when not valid.
  void adaptColors(const cv::Mat& left, const cv::Mat& right, PixelOrder order, const LabelImage& l,
                   const LabelImage& r, PoseEstimate* e);

  ColorAdapter adapter_;
  LabelIds label_ids_;  // each frame's labels and their coarse levels: the backend's upload cache keys
  bool have_track_ = false;
  Pose last_pose_;
  Pose last_search_pose_;  // the last frame's pose in the search frame
  std::function<double()> clock_;
};

}  // namespace stereo_ga_pose
