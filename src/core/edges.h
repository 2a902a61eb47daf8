// A ball's outline located to a fraction of a pixel in the colour image: along rays across the rim, where the
// colour is half the ball's and half the background's (docs/method.md, "Sub-pixel edges"). Internal to the
// refinement (sphere_measurement.cpp).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

namespace stereo_ga_pose
{
namespace detail
{
// The fit's sigma is conservative (where a frame mixes edge-located balls with blob-located ones, tighter edge
// sigmas would outweigh the blobs); the share of its square that the errors measured on renders fill, for a
// whole outline and for a partly hidden one.
constexpr double kEdgeVarianceRatio = 0.25;
constexpr double kEdgePartialVarianceRatio = 1.0;
// The same ball's edge errors in the two images are alike (the same shading, blur and cast, seen from nearly the
// same side), so they cancel in its disparity: their correlation, set on renders (docs/method.md, "Covariance").
constexpr double kEdgeCameraCorrelation = 0.8;

/// The centre of the outline through the sub-pixel edge crossings of `rim`'s pixels (those whose background side
/// faces outwards), in the colour image `image` (8-bit, 3 or 4 channels, colour first), around the predicted
/// ellipse (c0, semi-axes ax, ay): `centre`, its standard deviation per axis `sigma` (`whole`: a whole outline;
/// otherwise a partly hidden one, with a wider model) and the profiles' mean 25-75 % width `width_px`. False
/// where too few crossings fit.
bool fitEdges(const cv::Mat& image, const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& rim,
              const Eigen::Vector2d& c0, double ax, double ay, bool whole, Eigen::Vector2d* centre,
              Eigen::Vector2d* sigma, double* width_px);

}  // namespace detail
}  // namespace stereo_ga_pose
