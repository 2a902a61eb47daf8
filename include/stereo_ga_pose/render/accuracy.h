// Accuracy on rendered pairs: renders random poses with the renderer, estimates each, and summarizes the
// errors against ground truth. Shared by the `accuracy` tool, the bench and the tests.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stereo_ga_pose/core/pose_estimator.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

namespace stereo_ga_pose
{
struct FrameError;

/// One pair as the estimator was given it, for AccuracyOptions::on_pair.
struct AccuracyPair
{
  int index = 0;
  const StereoRig* rig = nullptr;  // what it was estimated through (raw: through K and D, see StereoRig::isRaw)
  cv::Mat left, right;             // BGR, after every degradation and any rectification
  Pose truth;                      // the marker's pose in the left camera's optical frame
  const PoseEstimate* estimate = nullptr;
  const FrameError* error = nullptr;  // its score against the truth
};

struct AccuracyOptions
{
  int pairs = 30;
  std::uint64_t seed = 7;
  double z_min = 0.5, z_max = 1.0;
  double max_angle_deg = 45.0;
  double margin_radii = 2.0;  // every ball this many projected radii inside both images (< 0: partly outside)
  double success_translation_m = 0.010;
  double success_rotation_deg = 5.0;
  RenderOptions render;
  /// For a calibrated rig (render.calibrated_rig): "raw" estimates on the raw images through K and D (the
  /// extrinsics from the calibrations' R and P, as a user gets them); "rectified" rectifies them first, as
  /// stereo_image_proc does, and estimates through P. Either way the error is taken in the left camera's
  /// optical frame.
  std::string input = "rectified";
  /// The model the scenes are drawn with (the balls' true colours); none: the estimator's model. A model with
  /// refitted colours (calibrate_colors) is checked on the scenes of the model it was fitted from.
  std::optional<ObjectModel> scene_model;
  /// Not empty: the frames are POV-Ray's (scripts/povray_scenes.py --background this, e.g. photo_card; its own
  /// random poses, 0.55-1.0 m, tilted up to 40 degrees, seed `seed`), rendered once into defaultSceneCache() and
  /// each image given noise sigma 2 and a JPEG round trip at 90, instead of this package's renderer. The
  /// estimator's model must be the one the script draws (config/model_4ball.yaml).
  std::string povray_background;
  std::string povray_script, povray_cache;  // empty: povrayScript(), defaultSceneCache()
  /// With povray_background: false renders the scenes without the marker; a frame then succeeds by refusing
  /// (not valid), and a valid pose counts as valid but wrong.
  bool marker = true;
  /// Called after each pair is estimated (null: not called): `accuracy --save-frames` writes the pairs with it, so
  /// that `estimate` can replay a row's frame exactly, noise and JPEG included.
  std::function<void(const AccuracyPair&)> on_pair;
};

struct FrameError
{
  Eigen::Vector3d error_m = Eigen::Vector3d::Zero();  // estimate - truth, left camera frame
  double translation_m;
  double rotation_deg;
  bool valid;
  bool success;
  double ms;
  StageTiming stages;                         // the estimate's own split of ms (PoseEstimate::timing)
  int attempts = 0;                           // cold search attempts (PoseEstimate::attempts)
  int seeds = 0;                              // blob poses in the first population (PoseEstimate::seeds)
  int spheres_refined = 0, spheres_seen = 0;  // PoseEstimate's (0 seen: the occlusion rule was not needed)
  StopReason stop = StopReason::Generations;
  double fitness;        // of the estimate
  double truth_fitness;  // of the ground-truth pose: what the search could have reached
  /// Normalized estimation error squared against the estimate's own covariance: position e^T S^-1 e over the
  /// 3x3 position block, rotation the same over the rotation vector of (estimate * truth^-1) and the 3x3 rotation
  /// block. A consistent covariance gives chi-square with 3 degrees of freedom: mean 3, 5 % above 7.81.
  double nees_position = 0.0, nees_rotation = 0.0;
};

struct AccuracyReport
{
  std::vector<FrameError> frames;
  double success_rate = 0.0;
  int valid_but_wrong = 0;  // frames reported valid that miss the success bounds: what a user would act on wrongly
  double median_translation_m = 0.0;
  double median_rotation_deg = 0.0;
  double median_ms = 0.0;
  double p90_translation_m = 0.0, p90_rotation_deg = 0.0;
  /// Over the successful frames: the mean signed error per axis (the bias) and its standard deviation.
  Eigen::Vector3d mean_error_m = Eigen::Vector3d::Zero(), spread_m = Eigen::Vector3d::Zero();
  /// Over the successful frames: mean NEES and the share above kNees95Bound3, for position and rotation.
  double nees_position_mean = 0.0, nees_position_above95 = 0.0;
  double nees_rotation_mean = 0.0, nees_rotation_above95 = 0.0;
  /// The refinement's measurement model checked at the true pose, over every blob it accepts in every frame:
  /// the RMS error of the measured centre projections (pixels, per image axis), and the RMS of that error
  /// divided by the sigma the blob was given (1 when the model is right).
  double centre_rms_px = 0.0, centre_normalized_rms = 0.0;
  int centres_measured = 0;
};

/// The named conditions of a real room, each `base` with one change: clean, warm and cool white-balance
/// casts (+-15 %), one ball hidden behind a box, a thin pole across two balls, four same-hue distractors, motion
/// blur, far (1.4-2.0 m), near (0.32-0.45 m, a ball may leave a view), dim light with noise, and glossy balls (a
/// specular highlight) through JPEG at quality 85 with noise 3.
std::vector<std::pair<std::string, AccuracyOptions>> roomConditions(const AccuracyOptions& base);

/// The conditions of real photographs behind the marker (POV-Ray scenes, see AccuracyOptions::povray_background):
/// photo_wall (a photo as the back wall 1.2-3 m away), photo_card (a photo card 100-250 mm behind the marker),
/// photo_same_hue (photo_card with a patch of each ball's own hue behind it), photo_dim (photo_wall at 55 %
/// light), and photo_no_marker (photo_card scenes with the marker left out: success is a refusal).
std::vector<std::pair<std::string, AccuracyOptions>> photoConditions(const AccuracyOptions& base);

/// Several markers in each rendered scene (the ideal rig; poses apart in both images): every model estimated alone
/// on the scenes, and all of them together on one shared classification (MultiPoseEstimator), frame by frame.
struct MultiAccuracyReport
{
  std::vector<std::string> models;              // frame_ids, in order
  std::vector<AccuracyReport> alone, together;  // per model
  int claimed_twice = 0;                        // frames where two valid poses put a ball on the same spot
  /// Medians over the frames, ms: the first model alone (its classification and search), all models together.
  /// Cold: each frame from scratch; tracked: the same frame again with tracking on, after a cold one.
  double alone_cold_ms = 0.0, together_cold_ms = 0.0, alone_tracked_ms = 0.0, together_tracked_ms = 0.0;
  /// What the models after the first add, as a share of what they cost alone: the median over the frames of
  /// (together - first alone) / (the others alone, summed). 1: no saving; the shared classification makes it less.
  double extra_cold = 0.0, extra_tracked = 0.0;
  /// Where a cold frame's time goes, medians in ms: the classification alone (the first model's) and shared (all
  /// models' colours), and per model its search (blob seeds and GA) and refinement when together.
  double alone_classify_ms = 0.0, together_classify_ms = 0.0;
  std::vector<double> together_search_ms, together_refine_ms;
};

MultiAccuracyReport measureMultiAccuracy(const std::vector<ObjectModel>& models, const EstimatorParams& params,
                                         const AccuracyOptions& o);

FrameError compareToTruth(const PoseEstimate& e, const Pose& truth, const AccuracyOptions& o);
AccuracyReport measureAccuracy(const ObjectModel& model, const EstimatorParams& params, const AccuracyOptions& o);

/// A row's cold frame time against another row's (the clean one), measured in the same seconds: both rows' pairs,
/// as measureAccuracy makes them, are estimated again in turn, pass by pass (every pair of the row, then every pair
/// of the other), `runs` times, and each pair's time is its fastest run. One row timed after the other takes in
/// whatever the machine's speed did in between; this ratio does not.
struct PairedTiming
{
  double row_ms = 0.0, other_ms = 0.0;  // medians over each row's pairs of their fastest run
  double ratio = 0.0;                   // row_ms / other_ms
};
/// A row's pairs as its estimator was given them, and the rig they went through: an AccuracyOptions::on_pair
/// that copies each pair, so that a row measured once can be timed again without being rendered again.
struct CapturedPairs
{
  std::optional<StereoRig> rig;
  std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
  void operator()(const AccuracyPair& p);
};
/// Throws ConfigError for runs < 1; rows without pairs give zeros.
PairedTiming timePairs(const ObjectModel& model, const EstimatorParams& params, const CapturedPairs& row,
                       const CapturedPairs& other, int runs = 3);
/// timePairs on both rows' pairs, each row measured (measureAccuracy) to capture them.
PairedTiming timeAgainst(const ObjectModel& model, const EstimatorParams& params, const AccuracyOptions& row,
                         const AccuracyOptions& other, int runs = 3);

}  // namespace stereo_ga_pose
