// A ball's blob in one label image: its pixels near a predicted ellipse (count, centroid, rim), and the circle
// through its visible arc when part of it is hidden. Internal to the refinement (sphere_measurement.cpp).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

namespace stereo_ga_pose
{
namespace detail
{
// The centroid noise of a binary blob comes from its rim: each rim pixel's label is a coin flip between
// "ball" and "background" (anti-aliasing, sensor noise, JPEG, blur), and a flip at (u, v) moves the centroid by
// ((u, v) - centroid) / n. So the centroid's variance along u is kRimFlipVariance * sum over rim pixels of
// (u - centroid)^2 / n^2, with n the pixel count. The factor was measured on renders (shading, noise, blur,
// glossy highlights, JPEG): `accuracy --conditions` prints the ratio of measured to predicted error (its
// "centre px (/ sigma)" column).
constexpr double kRimFlipVariance = 0.25;
// A blob whose pixel count strays from the predicted ellipse's area is partly hidden (or merged with a
// neighbour): its centroid moves by about the missing share times the radius (a cap of the disc, centred about
// 0.8 radii out, over the 1 - share that remain). Counts within kAreaSlack of the ellipse are the rim's own
// jitter (renders: 0.98-1.005 for whole balls), already in the rim term.
constexpr double kAreaSlack = 0.03;
constexpr double kAreaShift = 1.0;

struct Blob
{
  int n = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Vector2d rim_moment = Eigen::Vector2d::Zero();  // sum over rim pixels of (u - cu)^2, (v - cv)^2
  /// The rim pixels themselves, each with the sum of the directions to its neighbours outside the blob (which
  /// side the background is on: outwards on the ball's outline, inwards along an occluder's edge).
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> rim;
};

// The pixels carrying `bit` inside the ellipse (u, v, wx, wy): their count, centroid and rim moments. A rim
// pixel is a blob pixel with a 4-neighbour outside the blob.
Blob measureBlob(const cv::Mat& bits, std::uint8_t bit, const Eigen::Vector2d& uv, double wx, double wy);

// Only blobs clearly short of their ellipse are fitted as an arc: blur and JPEG shrink whole blobs by up to ~10 %,
// and a circle fitted to a smeared outline is worse than its centroid.
constexpr double kArcBelowRatio = 0.85;

// A ball partly hidden (a pole, a box's edge) keeps part of its outline, and that arc says where its centre
// is, where the blob's centroid (pulled away from the hidden part) does not. The ball's image is taken as the
// circle of the predicted ellipse's area, semi-axes (ax, ay) along u and v; rim pixels sit about half a pixel
// inside the true edge. Gauss-Newton on the centre over the rim pixels within [-1.5, +2] px of that circle
// whose background side faces outwards (an occluder's edge lies inside, with the background on its inner side). The
// centre's covariance is the fit's: s^2 (sum n n^T)^-1 with n the radial directions and s the residual spread (at least
// kArcEdgePx), plus a radius error of kArcRadiusPx along the arc's mean direction (a half arc moves its centre with the
// radius, a whole one does not).
bool fitVisibleArc(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& rim, const Eigen::Vector2d& start,
                   double ax, double ay, Eigen::Vector2d* centre, Eigen::Vector2d* sigma);

// The number of pixel centres of the image (cols x rows) inside the ellipse centred at uv with semi-axes ax, ay.
double visibleArea(const Eigen::Vector2d& uv, double ax, double ay, int cols, int rows);

}  // namespace detail
}  // namespace stereo_ga_pose
