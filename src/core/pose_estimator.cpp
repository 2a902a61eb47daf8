#include "stereo_ga_pose/core/pose_estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "stereo_ga_pose/core/color_calibration.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/tracking_roi.h"

namespace stereo_ga_pose
{
namespace
{
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
// Spheres seen in both images: in each, enough of the inner points have the sphere's colour and little of its ring.
int spheresSeen(const std::vector<EvaluationPoint>& points, int spheres, const OcclusionParams& occ)
{
  std::vector<int> inner(2 * spheres, 0), inner_hit(2 * spheres, 0), outer(2 * spheres, 0), outer_hit(2 * spheres, 0);
  for (const EvaluationPoint& p : points)
  {
    const int k = 2 * p.sphere + p.camera;
    (p.inner ? inner : outer)[k] += 1;
    (p.inner ? inner_hit : outer_hit)[k] += p.hit;
  }
  int seen = 0;
  for (int s = 0; s < spheres; ++s)
  {
    bool both = true;
    for (int cam = 0; cam < 2; ++cam)
    {
      const int k = 2 * s + cam;
      both = both && inner[k] > 0 && inner_hit[k] >= occ.min_inner_share * inner[k] &&
             outer_hit[k] <= occ.max_outer_share * std::max(1, outer[k]);
    }
    seen += both;
  }
  return seen;
}

double steadyMs() { return std::chrono::duration<double, std::milli>(Clock::now().time_since_epoch()).count(); }
}  // namespace

PoseEstimator::PoseEstimator(const ObjectModel& model, const StereoRig& rig, const EstimatorParams& params,
                             std::unique_ptr<FitnessBackend> backend, std::string backend_reason)
    : model_(model),
      classifier_(model.colors),
      rig_(rig),
      params_(params),
      backend_(std::move(backend)),
      backend_reason_(std::move(backend_reason)),
      adapter_(model.colors),
      clock_(steadyMs)
{
  params_.validate(params_.source);
  if (model_.spheres.empty())
  {
    throw ConfigError("object model has no spheres");
  }
  if (!backend_)
  {
    throw ConfigError("PoseEstimator needs a fitness backend (backends/registry.h: makePoseEstimator)");
  }
  if (backend_reason_.empty())
  {
    backend_reason_ = "backend " + backend_->name() + " (given by the caller)";
  }
  setup_ = EvaluationSetup::build(model_, rig_);
  backend_->configure(setup_);
  scorer_ = std::make_unique<LabelledScorer>(*backend_);
  search_ = std::make_unique<GeneticSearch>(params_.ga, *backend_);
  std::vector<Eigen::Vector3d> anchors;
  for (const auto& s : model_.spheres)
  {
    anchors.push_back(s.center);
  }
  search_->setAnchors(anchors);
}

std::string PoseEstimator::backendReason() const
{
  const std::string failure = backend_->failure();
  return failure.empty() ? backend_reason_ : "backend cpu: the device failed while running, fell back: " + failure;
}

void PoseEstimator::reset()
{
  have_track_ = false;
  search_->reset();
  if (adapter_.reset())
  {
    classifier_ = LabelClassifier(adapter_.colors());
  }
}

void PoseEstimator::setRig(const StereoRig& rig, bool keep_track)
{
  rig_ = rig;
  setup_ = EvaluationSetup::build(model_, rig_);
  backend_->configure(setup_);
  scorer_->invalidate();
  have_track_ = have_track_ && keep_track;
}

void PoseEstimator::setMinFitness(double min_fitness)
{
  EstimatorParams p = params_;
  p.min_fitness = min_fitness;
  p.validate("min_fitness");
  params_ = p;
}

void PoseEstimator::setFrameBudget(double max_frame_ms)
{
  EstimatorParams p = params_;
  p.ga.max_frame_ms = max_frame_ms;
  p.validate("ga.max_frame_ms");
  params_ = p;
}

void PoseEstimator::setClock(std::function<double()> now_ms) { clock_ = now_ms ? std::move(now_ms) : steadyMs; }

cv::Rect PoseEstimator::classificationRegion(int cam) const
{
  const CameraCalibration& c = rig_.camera(cam);
  const bool roi = params_.tracking.enabled && have_track_;
  return roi ? trackingRegion(rig_, cam, model_, params_, last_pose_) : cv::Rect(0, 0, c.width, c.height);
}

SearchSpace PoseEstimator::coldSpace() const { return coldSearchSpace(params_, rig_); }

LabelImage classifyCameraImage(const LabelClassifier& classifier, const StereoRig& rig, const cv::Mat& img,
                               PixelOrder order, int cam, const std::vector<cv::Rect>& regions,
                               const std::vector<const LabelView*>& views, std::vector<LabelImage>* view_images)
{
  const std::string name = cam == 0 ? "left image" : "right image";
  const Input culprit = cam == 0 ? Input::LeftImage : Input::RightImage;
  const CameraCalibration& c = rig.camera(cam);
  if (img.empty())
  {
    throw InputError(name + " is empty", culprit);
  }
  if (img.cols != c.width || img.rows != c.height)
  {
    throw InputError(name + " is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                         " but its calibration says " + std::to_string(c.width) + "x" + std::to_string(c.height),
                     culprit);
  }
  try
  {
    return classifier.classify(img, order, regions, name, views, view_images);
  }
  catch (const InputError& e)
  {
    throw InputError(e.what(), culprit);
  }
}

LabelImage PoseEstimator::classifyCamera(const cv::Mat& img, PixelOrder order, int cam, const cv::Rect& roi) const
{
  return classifyCameraImage(classifier_, rig_, img, order, cam, std::vector<cv::Rect>{roi});
}

PoseEstimate PoseEstimator::estimate(const cv::Mat& left, const cv::Mat& right, PixelOrder order,
                                     const FrameOptions& opt)
{
  const auto t0 = Clock::now();
  const double frame_start_ms = clock_();
  // A tracked frame can only look near the last pose: classify just that region of each image.
  const cv::Rect region[2] = {classificationRegion(0), classificationRegion(1)};
  StereoFrame frame;
  frame.images[0] = left;  // for the refinement's sub-pixel edges (references, not copies)
  frame.images[1] = right;
  frame.labels = StereoLabels(classifyCamera(left, order, 0, region[0]), classifyCamera(right, order, 1, region[1]),
                              label_ids_.next());
  const double classify_ms = msSince(t0);
  PoseEstimate e = search(frame, opt, frame_start_ms);
  if (params_.colors.adapt)
  {
    adaptColors(left, right, order, frame.labels.left, frame.labels.right, &e);
  }
  e.timing.classify_ms = classify_ms;
  e.classified_fraction = static_cast<double>(region[0].area() + region[1].area()) /  // both clipped to the image
                          (static_cast<double>(left.total()) + static_cast<double>(right.total()));
  e.timing.total_ms = msSince(t0);
  return e;
}

void PoseEstimator::adaptColors(const cv::Mat& left, const cv::Mat& right, PixelOrder order, const LabelImage& l,
                                const LabelImage& r, PoseEstimate* e)
{
  bool changed = false;
  if (e->valid && e->fitness >= params_.min_fitness)
  {
    // Confident (not valid through the occlusion rule alone): the pixels at the inner evaluation points.
    const LabelImage labels[2] = {l, r};
    std::vector<EvaluationPoint> points;
    countPose(setup_, labels, last_search_pose_, &points);
    const cv::Mat images[2] = {left, right};
    std::vector<ColorSamples> samples;
    sampleAtPoints(model_, images, order, points, &samples);
    changed = adapter_.update(samples, params_.colors);
  }
  else if (!e->valid)
  {
    changed = adapter_.reset();  // lost: the model's windows, and a new reference on the next confident frame
  }
  if (changed)
  {
    classifier_ = LabelClassifier(adapter_.colors());
  }
  e->hue_shift_deg = adapter_.largestOffsetDeg();
}

PoseEstimate PoseEstimator::estimateFromLabels(const LabelImage& left, const LabelImage& right, const FrameOptions& opt)
{
  StereoFrame frame;
  frame.labels = StereoLabels(left, right);
  return estimateFrame(std::move(frame), opt);
}

PoseEstimate PoseEstimator::estimateFrame(StereoFrame frame, const FrameOptions& opt)
{
  frame.labels.id = label_ids_.next();
  return search(frame, opt, clock_());
}

PoseEstimate PoseEstimator::search(const StereoFrame& frame, const FrameOptions& opt, double frame_start_ms)
{
  const auto t0 = Clock::now();
  SearchContext ctx{setup_, params_, *search_, *scorer_, [this, frame_start_ms] { return clock_() - frame_start_ms; }};
  const bool tracked = params_.tracking.enabled && have_track_;
  const SearchResult s =
      tracked ? trackingSearch(ctx, frame, last_pose_)
              : coldSearch(
                    ctx, frame,
                    [&](const PyramidBudget& budget)
                    {
                      return buildLabelPyramid(frame.labels, params_.dilation_px,
                                               static_cast<int>(model_.colors.size()), label_ids_, budget);
                    },
                    coldSpace());
  PoseEstimate e;
  e.pose = s.best.pose;
  e.search_pose = s.best.pose;
  e.fitness = s.best.fitness;
  e.counts = s.best.counts;
  e.refined = s.best.refined;
  e.spheres_refined = static_cast<int>(s.best.spheres_kept.size());
  e.backend = backend_->name();
  e.tracked = tracked;
  e.generations = s.generations;
  e.attempts = s.attempts;
  e.seeds = s.seeds;
  e.from_blobs = s.from_blobs;
  e.stop = s.stop;
  e.timing.refine_ms = s.refine_ms;
  e.timing.search_ms = msSince(t0) - s.refine_ms;
  e.covariance = estimateCovariance(s.best, model_, rig_);
  if (!rig_.isRaw())
  {
    // The search ran in the left rectified frame; the pose is reported in the camera's optical frame, the
    // frame the image header names (image_geometry's convention): p_camera = R_left^T p_rectified. The
    // covariance's position and rotation (fixed axes) blocks turn with it.
    e.pose = rig_.toCameraFrame(e.pose);
    Eigen::Matrix<double, 6, 6> B = Eigen::Matrix<double, 6, 6>::Zero();
    B.topLeftCorner<3, 3>() = rig_.rectification().transpose();
    B.bottomRightCorner<3, 3>() = rig_.rectification().transpose();
    e.covariance = B * e.covariance * B.transpose();
  }
  const bool finite =
      std::isfinite(e.fitness) && e.pose.t.allFinite() && e.pose.q.coeffs().allFinite() && e.covariance.allFinite();
  const LabelImage labels[2] = {frame.labels.left, frame.labels.right};
  std::vector<EvaluationPoint> points;
  const OcclusionParams& occ = params_.occlusion;
  // Balls merged with background of their colour are judged by their outlines, not their rings, against the floor:
  // weaker evidence than the rings', so only where the budget did not cut the search short (SearchResult::cut), so
  // that no rival the whole search would have found is missing. Cut short, such a frame is refused.
  // And a pose below min_fitness is valid by its fitted spheres only once the search settled on it (a whole GA
  // attempt, or a blob stage the budget did not cut: SearchResult::settled); else by its fitness alone.
  const bool occlusion_rule = occ.min_spheres > 0 && e.fitness < params_.min_fitness && s.settled &&
                              (e.fitness >= occ.min_fitness || (!s.cut && s.best.evidence_fitness >= occ.min_fitness));
  if (opt.evaluation_points || occlusion_rule)
  {
    countPose(setup_, labels, s.best.pose, &points);
    e.spheres_seen = spheresSeen(points, static_cast<int>(model_.spheres.size()), occ);
  }
  // Under the occlusion rule, refinement's kept spheres are the evidence: each was found in both images, of
  // the right size, where one rigid pose reprojects it within refine.max_residual_m. Without refinement the
  // photometric test (spheres seen) decides.
  // A sphere located only by its outline inside a blob merged with same-coloured background counts only where
  // every kept sphere's outline is clear (occlusion.min_outline_support).
  const int evidence =
      params_.refine.enabled ? evidenceSpheres(s.best.measurements, occ.min_outline_support) : e.spheres_seen;
  // A pose that turns a ball the fit dropped partly out from behind a nearer one, where the image shows none of it,
  // is one of two that the balls in view fit alike (leavesDroppedBallInView): not valid. Looked at last, only for a
  // pose valid otherwise.
  e.valid = finite && (!params_.refine.enabled || e.refined) &&
            (e.fitness >= params_.min_fitness || (occlusion_rule && evidence >= occ.min_spheres)) &&
            !(params_.refine.enabled && leavesDroppedBallInView(setup_, labels, s.best.pose, s.best.spheres_kept));
  if (opt.evaluation_points)
  {
    e.points = std::move(points);
  }
  last_search_pose_ = s.best.pose;
  have_track_ = params_.tracking.enabled && e.valid;
  if (have_track_)
  {
    last_pose_ = s.best.pose;  // the search frame, where the next search starts
  }
  e.timing.total_ms = msSince(t0);
  return e;
}

}  // namespace stereo_ga_pose
