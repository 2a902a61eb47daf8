// Local refinement after the GA: each sphere is measured near the GA's pose in both images (blob centroids, then
// the outlines' sub-pixel edges, each less the conic's shift; sphere_measurement.cpp), and the pose that best
// reprojects the sphere centres onto those measurements (weighted least squares; pose_fit.cpp) is the refined
// pose, whose normal equations the uncertainty model inverts. docs/method.md has the model.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/stereo_frame.h"

namespace stereo_ga_pose
{
struct RefineParams
{
  bool enabled = true;
  /// Passes of measure-then-fit. Every pass but the last measures the blobs' centroids (they bring the pose near);
  /// the last measures the outlines' sub-pixel edges at that pose (refine.edges).
  int iterations = 2;
  /// Locate each ball by its outline's sub-pixel edges in the colour image (where a ray's colour is half the
  /// ball's and half the background's) rather than by its binary blob, whose thresholded rim shading, casts and
  /// blur move. A frame without its colour images uses the blob.
  bool edges = true;
  double window_scale = 1.6;  // blob search window radius, in projected sphere radii
  /// Blob pixel count / predicted ellipse area accepted for a sphere. Low, because a ball a pole crosses keeps
  /// about 40 % of its pixels and its visible arc still locates it; the blob's sigma grows with what is missing.
  double min_area_ratio = 0.25;
  double max_area_ratio = 1.5;
  /// A sphere whose measured centre misses the fitted pose's reprojection by more than this, across the line of
  /// sight at the sphere's depth, in either image (a partly occluded blob has a shifted centroid), is dropped
  /// and the fit redone, as long as three spheres remain.
  double max_residual_m = 0.002;
  double fitness_tolerance = 0.02;  // refined pose kept unless its fitness drops by more than this
};

/// One sphere seen in both images.
struct SphereMeasurement
{
  int sphere = -1;         // index into the model's spheres
  Eigen::Vector3d center;  // in the model frame
  /// Where the centre projects, as seen: the outline's (or the blob's) centre less the conic's shift.
  Eigen::Vector2d uv[2];
  /// Its standard deviation along u and v: from the edge fit's residuals, or from the blob's shape.
  Eigen::Vector2d sigma_px[2];
  /// The outline's measured 25-75 % edge width in pixels where the sub-pixel edges located it (blur, JPEG and
  /// defocus widen it); 0 where the blob did.
  double edge_width_px[2] = {0.0, 0.0};
  /// The correlation of its left and right errors, per image axis (edges: alike in both views); 0: independent.
  double camera_correlation = 0.0;
  /// In either image its blob had merged with background of its colour and only its outline located it: weaker
  /// evidence that the ball is there (the occlusion rule counts it only where its outline is clear).
  bool merged = false;
  /// Per image where it merged, how clearly its outline stands out at the fitted centre (detail::outlineSupport:
  /// the share of its inner points of its colour times the mean colour step across the outline, 0-1); 1 where its
  /// blob located it.
  double outline_support[2] = {1.0, 1.0};
  /// The share of sigma_px^2 that is its error's variance, per image: the fit weighs edge-located balls with a
  /// conservative sigma (so that they do not outweigh blob-located ones in the same frame), the pose's covariance
  /// takes their calibrated size (ReprojectionSystem::meat).
  double variance_ratio[2] = {1.0, 1.0};
};

/// How many of a fit's kept spheres are evidence that the marker is there, for occlusion.min_spheres: every one
/// located by its blob, and those merged with background of their colour (located by their outline alone) only
/// where every kept sphere's outline stands out by `min_outline_support` in both images: one blurred by a same-hue
/// background or half hidden can pull the fit a few degrees, and the rule leans on the fit.
int evidenceSpheres(const std::vector<SphereMeasurement>& kept, double min_outline_support);

/// Whether `pose` leaves part of a sphere the fit dropped (not in `kept`) in view beside a nearer kept sphere where
/// the image shows none of its colour: in either image, the part of its disc outside the nearer kept discs is
/// 20-50 % of it (at least 6 pixels) and under a quarter of that part's labels carry its colour. Seen along the line
/// through two of its balls, a marker whose nearer ball hides the other all but entirely is fitted by the three
/// balls that show about as well at a pose some degrees off, which turns the hidden ball partly out from behind;
/// at the true pose it stays hidden. A ball hidden by something else and predicted mostly in view (above half of
/// its disc) is the occlusion rule's, not this.
bool leavesDroppedBallInView(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& pose,
                             const std::vector<int>& kept);

/// The evidence of every sphere near its projection at `pose`, in both images of `frame`: its outline's sub-pixel
/// edges in the colour image (refine.edges, where the frame has its images), else its blob's centroid or visible
/// arc in the labels. Spheres whose blob is missing, mostly outside the image or of the wrong size
/// (refine.min/max_area_ratio) in either image are left out, except a blob larger than its ball (the ball merged
/// with background of its colour), which its outline's edges locate where refine.edges is on and the frame has its
/// images. `coarse` (the refinement's passes before the last): blobs by their centroids, edges only for merged ones.
std::vector<SphereMeasurement> measureSpheres(const EvaluationSetup& setup, const StereoFrame& frame, const Pose& pose,
                                              const RefineParams& params, bool coarse = false);

/// The weighted reprojection problem at `pose`: H = sum J^T W J, g = sum J^T W r, chi2 = sum r^T W r over the
/// measurements (residual r = projection - measurement, W = diag(1 / sigma^2)), with J the derivative of the
/// pixel by (dt, dtheta): a translation and a rotation about the parent frame's fixed axes, applied as
/// R <- exp(dtheta) R, t <- t + dt. `residuals` is the number of scalar residuals (4 per measurement).
struct ReprojectionSystem
{
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  /// sum J^T W S W J, S each ball's left-right error covariance per image axis (variance_ratio sigma^2, with
  /// camera_correlation): the pose's covariance is H^-1 meat H^-1 (H^-1 where the correlations are 0 and the
  /// ratios 1, where meat == H).
  Eigen::Matrix<double, 6, 6> meat = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  double chi2 = 0.0;
  int residuals = 0;
  /// sum J^T W e over the measurements for a shift e of every centre by one pixel along u (along v) in both
  /// images: how an error common to all blobs (shading moves every rim towards the light) moves the solution,
  /// dx = -H^-1 common_u per pixel.
  Eigen::Matrix<double, 6, 1> common_u = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> common_v = Eigen::Matrix<double, 6, 1>::Zero();
  /// The same for a shift along u in the left image only: an error the two views do not share, such as shading
  /// seen from two sides, biases every disparity, so depth.
  Eigen::Matrix<double, 6, 1> common_disparity = Eigen::Matrix<double, 6, 1>::Zero();
};
ReprojectionSystem reprojectionSystem(const StereoRig& rig, const std::vector<SphereMeasurement>& m, const Pose& pose);

struct RefineResult
{
  Pose pose;
  bool ok = false;
  int spheres_used = 0;
  std::vector<int> spheres_kept;                // indices into the model's spheres that the final fit used
  std::vector<SphereMeasurement> measurements;  // theirs, as the final fit used them
  double rms_m = 0.0;  // the final fit's reprojection residual across the line of sight, metres at each sphere's depth
};

namespace detail
{
/// The reprojection fit of `m` from `start` (its Kabsch alignment first) in which every kept sphere misses its
/// measurement by at most `max_residual_m` across the line of sight: while one misses more, the sphere whose
/// absence leaves the others' worst miss smallest is dropped from `m`. False where fewer than three remain or a fit
/// fails; `rms_m`: the kept spheres' RMS miss. (refinePose's fit; here for the tests.)
bool fitConsistent(const StereoRig& rig, std::vector<SphereMeasurement>* m, const Pose& start, double max_residual_m,
                   Pose* fit, double* rms_m);
}  // namespace detail

/// refine.iterations passes of measureSpheres and the reprojection fit from `start` (detail::fitConsistent, with
/// refine.max_residual_m); not ok when fewer than three spheres remain or a fit fails.
RefineResult refinePose(const EvaluationSetup& setup, const StereoFrame& frame, const Pose& start,
                        const RefineParams& params);

}  // namespace stereo_ga_pose
