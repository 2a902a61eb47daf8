// A ball's outline in the colour image where its blob has merged with background of its colour (a same-hue card
// or patch behind it): the labels cannot say where the ball ends, the colour step at its limb can. Internal to the
// blob seeds and the refinement.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "stereo_ga_pose/core/evaluation.h"

namespace stereo_ga_pose
{
namespace detail
{
/// How clearly a ball's outline stands out at the ellipse (c, rx, ry) in one image, 0-1: the share of points
/// halfway inside it whose label carries `bit` (under half: 0) times the mean colour step across it, between points
/// 1.5 px inside and outside it on each of 16 rays (|dB| + |dG| + |dR|, capped at 45 8-bit units). A ball put
/// anywhere on background of its colour fills the first; only at its own outline does the second stay high all
/// round. `image`: 8-bit, 3 or 4 channels, colour first; `bits`: the labels, the image's size.
/// `occluders` (u, v, radius in px; may be null): discs in front of the ball, such as a nearer ball of the same
/// object: the rays whose points fall in one are left out, so that a ball half hidden by another is judged by the
/// outline it shows. Where every ray falls in one, 0.
double outlineSupport(const cv::Mat& image, const cv::Mat& bits, std::uint8_t bit, const Eigen::Vector2d& c, double rx,
                      double ry, const std::vector<Eigen::Vector3d>* occluders = nullptr);

/// Into `out` (cleared first): the discs of `discs` (u, v, radius in px; a radius <= 0: not in view) nearer the camera
/// than disc `k` (`ranges`: each one's distance from it) that overlap that disc: the balls that hide part of its
/// outline, as outlineSupport's occluders.
void discsInFront(const std::vector<Eigen::Vector3d>& discs, const std::vector<double>& ranges, std::size_t k,
                  std::vector<Eigen::Vector3d>* out);

/// Sphere `k` of `setup` at `pose` in image `cam`: its disc as discsInFront reads it (u, v, the larger semi-axis in
/// px; -1 where it is not in view), its semi-axes (rx, ry) and its distance from the camera.
void sphereDisc(const EvaluationSetup& setup, const Pose& pose, int cam, std::size_t k, Eigen::Vector3d* disc,
                Eigen::Vector2d* radii, double* range);

struct OutlineCircle
{
  Eigen::Vector2d c;
  double radius_px;
  double support;  // outlineSupport there
};

/// The circle of highest outline support near `start` (whose support it need not hold): a pattern search by steps
/// in u, v and radius, from an eighth of its radius (1 px at least) halved down to half a pixel, the radius kept in
/// [r_min, r_max].
OutlineCircle polishOutlineCircle(const cv::Mat& image, const cv::Mat& bits, std::uint8_t bit, OutlineCircle start,
                                  double r_min, double r_max);

/// Circles of radius [r_lo, r_hi] px centred in `box` whose outline support reaches `min_support`, the best first,
/// at most `max_circles`, none centred within 0.7 radii of a better one: the colour gradient's votes for centres
/// (a Hough transform), the strongest peaks on pixels of the colour each given its best radius by the support (and
/// the best one well outside it where that scores nearly as well: shading inside a ball can step like its outline)
/// and refined by a pattern search.
std::vector<OutlineCircle> findOutlineCircles(const cv::Mat& image, const cv::Mat& bits, std::uint8_t bit,
                                              const cv::Rect& box, double r_lo, double r_hi, double min_support,
                                              int max_circles);

}  // namespace detail
}  // namespace stereo_ga_pose
