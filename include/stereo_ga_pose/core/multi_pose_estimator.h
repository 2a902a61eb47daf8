// Several object models in one stereo stream: one classification per frame for all of them, then each model's
// own search and tracking (a PoseEstimator each) on that shared label image, and an exclusion pass so that no
// ball supports two models' poses. With one model it is exactly that model's PoseEstimator.
//
// The exclusion rule: the valid poses are taken best fitness first. Each one claims, in both images, the pixels of
// its balls' colours inside its projected balls (grown by kClaimScale). A later model whose valid pose puts a ball
// on pixels already claimed in that ball's colour (more than kConflictShare of its disc, in either image) is
// searched again, cold, on the labels with every claimed pixel's claimed colours removed; what that search finds
// (valid or not) is its estimate, and a valid one claims in turn. Invalid poses claim nothing.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "stereo_ga_pose/core/pose_estimator.h"

namespace stereo_ga_pose
{
/// The colour classes one classification of `models` needs: each distinct class once (sameClassification), in the
/// order first met; `bits` (when given) gets per model the shared bit of each of its colours. Throws ConfigError
/// when two models share a frame_id or the classes do not fit a label image (kMaxColors).
std::vector<ColorClass> sharedColorClasses(const std::vector<const ObjectModel*>& models,
                                           std::vector<std::vector<int>>* bits = nullptr);

class MultiPoseEstimator
{
 public:
  /// A claimed ball's disc, as a multiple of its projected radius (plus one pixel): its anti-aliased rim too.
  static constexpr double kClaimScale = 1.15;
  /// A ball conflicts when more than this share of its projected disc is claimed in its colour.
  static constexpr double kConflictShare = 0.3;

  /// One estimator per model, in the order results are reported, all built for the same rig. Throws ConfigError
  /// when there is none, when two models share a frame_id, when the models' distinct colour classes do not fit a label
  /// image (8), or when colors.adapt is on with several models (the classification is shared, so no model may turn its
  /// windows).
  explicit MultiPoseEstimator(std::vector<std::unique_ptr<PoseEstimator>> estimators);

  /// Classifies both images once with the union of the models' colours, then estimates every model: one estimate
  /// per model, in the constructor's order. Throws InputError as PoseEstimator::estimate does.
  std::vector<PoseEstimate> estimate(const cv::Mat& left, const cv::Mat& right, PixelOrder order,
                                     const FrameOptions& opt = {});

  std::size_t size() const { return estimators_.size(); }
  PoseEstimator& at(std::size_t i) { return *estimators_[i]; }
  const PoseEstimator& at(std::size_t i) const { return *estimators_[i]; }
  /// The colour classes the images are classified with: each distinct class of the models once.
  const std::vector<ColorClass>& colors() const { return colors_; }
  /// Bit of the shared label image that model `i`'s colour `c` reads.
  int unionBit(std::size_t i, int c) const { return union_bit_[i][c]; }

  void reset();
  void setRig(const StereoRig& rig, bool keep_track = false);
  void setMinFitness(double min_fitness);
  void setFrameBudget(double max_frame_ms);
  void setClock(const std::function<double()>& now_ms);

 private:
  /// A ball's projected disc in one image, clipped to it: the pixels whose centres lie in the ellipse about `uv`
  /// with radii scale * (rx, ry) + 1.
  struct Disc
  {
    int cam = 0;
    std::uint8_t bit = 0;  // the ball's colour in the shared image
    double u = 0.0, v = 0.0, ax = 0.0, ay = 0.0;
    int x0 = 0, x1 = -1, y0 = 0, y1 = -1;  // inclusive bounds, inside the image
    bool contains(int x, int y) const;
    bool overlaps(const Disc& o) const { return x0 <= o.x1 && o.x0 <= x1 && y0 <= o.y1 && o.y0 <= y1; }
  };
  /// Model i's label image from a shared one (the shared image itself where its colours are the first bits).
  LabelImage modelLabels(std::size_t i, const LabelImage& shared) const;
  /// Model i's valid pose has a ball on pixels the `claims` already hold in that ball's colour.
  bool conflicts(std::size_t i, const PoseEstimate& e, const std::vector<Disc>& claims) const;
  void claim(std::size_t i, const PoseEstimate& e, std::vector<Disc>* claims) const;
  /// Calls f(disc) for each of model i's balls at `e` in each image it projects into, its disc grown by `scale`;
  /// stops when f returns true.
  template <typename F>
  void forEachBall(std::size_t i, const PoseEstimate& e, double scale, F f) const;

  std::vector<std::unique_ptr<PoseEstimator>> estimators_;
  std::vector<ColorClass> colors_;
  std::vector<std::vector<int>> union_bit_;
  std::vector<LabelView> views_;  // per model
  /// The views the classification writes (models whose colours are not the shared image's first bits), and per
  /// model its index among them (-1: it reads the shared image).
  std::vector<const LabelView*> written_views_;
  std::vector<int> written_view_of_;
  std::unique_ptr<LabelClassifier> classifier_;  // of colors_
};

}  // namespace stereo_ga_pose
