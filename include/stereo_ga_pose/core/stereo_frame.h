// One stereo pair on its way through the estimator: the colour images and their label images, with the
// identity that backends key their uploads on. Classification makes it; the search and the refinement read it.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <utility>

#include "stereo_ga_pose/core/label_image.h"

namespace stereo_ga_pose
{
/// Hands out label identities: each set of label images an estimator makes (a frame's exact labels, each coarse
/// level) gets the next number, so a backend's upload cache never mistakes one set for another. 0 is never
/// handed out: it means "not cached, upload every time".
class LabelIds
{
 public:
  std::uint64_t next() { return ++last_; }

 private:
  std::uint64_t last_ = 0;
};

/// One frame's label images at one search level, both cameras. Copies share pixels and identity.
struct StereoLabels
{
  StereoLabels() = default;
  /// `id` from a LabelIds; 0 (the default): uploaded on every use.
  StereoLabels(LabelImage l, LabelImage r, std::uint64_t id = 0) : left(std::move(l)), right(std::move(r)), id(id) {}
  const LabelImage& operator[](int cam) const { return cam == 0 ? left : right; }
  LabelImage left, right;
  std::uint64_t id = 0;
};

/// A frame from classification to the estimate: the colour images (CV_8UC3 or CV_8UC4, colour channels first,
/// the labels' size; empty where only labels were given, and then the refinement uses the blobs' centroids) and
/// their exact labels.
struct StereoFrame
{
  cv::Mat images[2];
  StereoLabels labels;
  /// The colour image of camera `cam` when it can be read beside its labels (same size, 8-bit, 3 or 4 channels);
  /// an empty one otherwise.
  cv::Mat colourImage(int cam) const
  {
    const cv::Mat& image = images[cam];
    const cv::Mat& bits = labels[cam].bits;
    const bool usable = !image.empty() && image.size() == bits.size() && image.depth() == CV_8U &&
                        (image.channels() == 3 || image.channels() == 4);
    return usable ? image : cv::Mat();
  }
};

}  // namespace stereo_ga_pose
