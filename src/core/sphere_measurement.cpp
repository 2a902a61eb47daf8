#include <algorithm>
#include <cmath>

#include "blob.h"
#include "edges.h"
#include "outline.h"
#include "stereo_ga_pose/core/refinement.h"

namespace stereo_ga_pose
{
namespace
{
using detail::Blob;
using detail::fitEdges;
using detail::fitVisibleArc;
using detail::kArcBelowRatio;
using detail::kAreaShift;
using detail::kAreaSlack;
using detail::kEdgeCameraCorrelation;
using detail::kEdgePartialVarianceRatio;
using detail::kEdgeVarianceRatio;
using detail::kRimFlipVariance;
using detail::measureBlob;
using detail::outlineSupport;
using detail::visibleArea;

// leavesDroppedBallInView: the share of a dropped ball's disc left in view beside nearer kept balls that it judges,
// the fewest pixels, the share of them of its colour below which the image contradicts the pose, and the margin
// (px) around a nearer disc that its anti-aliased rim takes.
constexpr double kInViewLow = 0.2, kInViewHigh = 0.5;
constexpr int kInViewMinPixels = 6;
constexpr double kInViewColourShare = 0.25;
constexpr double kNearerRimPx = 1.0;

// A ball mostly outside the image is left out: its arc is too short to say where its centre is.
constexpr double kMinVisibleShare = 0.4;
constexpr int kMergedRays = 48;

// projectSphere's radii are the cone's angular radius, tan(alpha), times the focal length: the disc a sphere
// on the optical axis projects to. Off the axis, at angle theta, the cone cuts the image plane in an ellipse
// with semi-axes sin(alpha) cos(alpha) / (cos^2 theta - sin^2 alpha) and sin(alpha) / sqrt(cos^2 theta -
// sin^2 alpha): an area larger by cos^3 alpha / (cos^2 theta - sin^2 alpha)^(3/2), about 1 / cos^3 theta (1.2 at
// 20 degrees), which is what a blob's pixel count is compared with.
double ellipseAreaFactor(const StereoRig& rig, int cam, const Eigen::Vector3d& p, double radius)
{
  double depth = 0.0;
  rig.project(cam, p, &depth);
  const double d = (p - rig.centre(cam)).norm();
  const double cos_theta = depth / d, sin_alpha = radius / d;
  const double cos2_alpha = 1.0 - sin_alpha * sin_alpha;
  const double denom = cos_theta * cos_theta - sin_alpha * sin_alpha;
  return denom > 0.0 ? std::pow(cos2_alpha / denom, 1.5) : 1.0;
}

// Each sphere's disc in image `cam` at `pose` (u, v, radius in px; radius -1 where it is not in view), its semi-axes
// (`radii`, when given) and its distance from the camera: which balls of the marker hide part of which
// (detail::discsInFront).
void sphereDiscs(const EvaluationSetup& setup, const Pose& pose, int cam, std::vector<Eigen::Vector3d>* disc,
                 std::vector<double>* range, std::vector<Eigen::Vector2d>* radii = nullptr)
{
  const std::size_t ns = setup.spheres.size();
  disc->resize(ns);
  range->resize(ns);
  if (radii)
  {
    radii->resize(ns);
  }
  Eigen::Vector2d r;
  for (std::size_t k = 0; k < ns; ++k)
  {
    detail::sphereDisc(setup, pose, cam, k, &(*disc)[k], radii ? &(*radii)[k] : &r, &(*range)[k]);
  }
}
}  // namespace

std::vector<SphereMeasurement> measureSpheres(const EvaluationSetup& setup, const StereoFrame& frame, const Pose& pose,
                                              const RefineParams& params, bool coarse)
{
  std::vector<SphereMeasurement> out;
  // Each sphere's disc in each image and its distance from the camera, for the balls in front of it.
  const std::size_t ns = setup.spheres.size();
  std::vector<Eigen::Vector3d> disc[2];
  std::vector<Eigen::Vector2d> radii[2];
  std::vector<double> range[2];
  for (int cam = 0; cam < 2; ++cam)
  {
    sphereDiscs(setup, pose, cam, &disc[cam], &range[cam], &radii[cam]);
  }
  std::vector<Eigen::Vector3d> in_front;
  for (std::size_t k = 0; k < ns; ++k)
  {
    const auto& sp = setup.spheres[k];
    const Eigen::Vector3d p = pose.apply(sp.center);
    SphereMeasurement m;
    m.sphere = static_cast<int>(k);
    m.center = sp.center;
    bool ok = true;
    for (int cam = 0; cam < 2 && ok; ++cam)
    {
      // The object's own balls nearer the camera whose discs overlap this one's: their rays are not its outline.
      detail::discsInFront(disc[cam], range[cam], k, &in_front);
      const std::vector<Eigen::Vector3d>* occluders = in_front.empty() ? nullptr : &in_front;
      // Its disc from sphereDiscs (radius -1: not in view).
      const Eigen::Vector2d uv = disc[cam][k].head<2>();
      const double rx = radii[cam][k].x(), ry = radii[cam][k].y();
      Eigen::Vector2d conic;
      if (disc[cam][k].z() < 0.0 || rx < 1.0 || ry < 1.0 || !setup.rig.silhouetteCentre(cam, p, sp.radius, &conic))
      {
        ok = false;
        break;
      }
      // A ball cut by the image's border has a clipped blob whose centroid is pulled inwards: only the arc of its
      // outline inside the image locates it. (Off the axis the ellipse's long semi-axis exceeds the disc's radius
      // by about 1 / cos theta: 1.1 covers 25 degrees.)
      const cv::Mat& bits = frame.labels[cam].bits;
      const double reach = 1.1 * std::max(rx, ry) + 1.0;
      const bool clipped = uv.x() - reach < 0.0 || uv.y() - reach < 0.0 || uv.x() + reach > bits.cols - 1 ||
                           uv.y() + reach > bits.rows - 1;
      Blob b = measureBlob(bits, sp.color_bit, uv, params.window_scale * rx, params.window_scale * ry);
      const double area_factor = ellipseAreaFactor(setup.rig, cam, p, sp.radius);
      const double equal_area = std::sqrt(area_factor);
      double expected = M_PI * rx * ry * area_factor;
      if (clipped)
      {
        // What of the ellipse lies in the image, and the outline without the pixels along the image's edge.
        expected = visibleArea(uv, rx * equal_area, ry * equal_area, bits.cols, bits.rows);
        b.rim.erase(std::remove_if(b.rim.begin(), b.rim.end(),
                                   [&](const auto& rp)
                                   {
                                     return rp.first.x() <= 0.0 || rp.first.y() <= 0.0 ||
                                            rp.first.x() >= bits.cols - 1 || rp.first.y() >= bits.rows - 1;
                                   }),
                    b.rim.end());
      }
      const double ratio = b.n / std::max(expected, 1.0);
      const cv::Mat image = frame.colourImage(cam);
      const bool have_image = !image.empty();
      // A blob far larger than its ball is the ball merged with background of its colour (a same-hue card, grass
      // behind a green ball): the labels cannot say where the ball ends, its outline in the colour image can.
      const bool merged = ratio > params.max_area_ratio && !clipped && params.edges && have_image;
      ok = expected >= kMinVisibleShare * M_PI * rx * ry * area_factor && ratio >= params.min_area_ratio &&
           (ratio <= params.max_area_ratio || merged);
      if (!ok)
      {
        break;
      }
      if (merged)
      {
        // The rays across the predicted outline, every 7.5 degrees, stand in for the blob's rim pixels.
        const double ax = rx * equal_area, ay = ry * equal_area;
        std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> rim;
        for (int k = 0; k < kMergedRays; ++k)
        {
          const double a = 2.0 * M_PI * (k + 0.5) / kMergedRays;
          rim.emplace_back(conic + Eigen::Vector2d(ax * std::cos(a), ay * std::sin(a)),
                           Eigen::Vector2d(std::cos(a) / ax, std::sin(a) / ay));
        }
        Eigen::Vector2d centre, sigma;
        double width = 0.0;
        if (!fitEdges(image, rim, conic, ax, ay, false, &centre, &sigma, &width))
        {
          ok = false;
          break;
        }
        m.edge_width_px[cam] = width;
        m.variance_ratio[cam] = kEdgePartialVarianceRatio;
        m.merged = true;
        if (!coarse)  // read from the last pass's measurements only
        {
          m.outline_support[cam] = outlineSupport(image, bits, sp.color_bit, centre, ax, ay, occluders);
        }
        m.uv[cam] = centre - (conic - setup.rig.project(cam, p));
        m.sigma_px[cam] = sigma.cwiseMax(0.02);
        continue;
      }
      // The blob's centroid is its ellipse's centre, displaced from the projection of the sphere's centre
      // (the conic's shift, 1 / (1 - R^2 / z^2), different in each camera, so it biases disparity and depth):
      // take off the shift the current pose predicts, so that the fit sees the centres' projections.
      const double n2 = static_cast<double>(b.n) * b.n;
      const double shape = kAreaShift * std::max(0.0, std::abs(1.0 - ratio) - kAreaSlack);
      const Eigen::Vector2d shift(shape * rx, shape * ry);
      Eigen::Vector2d centre = b.centroid;
      Eigen::Vector2d sigma = (kRimFlipVariance * b.rim_moment / n2 + shift.cwiseAbs2()).cwiseSqrt();
      // The outline's sub-pixel edges, where the frame has its colour images (refine.edges): the rays start at
      // the centroid of a whole blob, at the predicted centre of one partly hidden or clipped (a hidden part moves
      // the blob's centroid, not the edges that remain). Otherwise, a blob short of its ellipse: its visible arc
      // may locate the centre better than its centroid does. A clipped one: only its arc does.
      const bool whole = !clipped && ratio >= kArcBelowRatio;
      Eigen::Vector2d edge_centre = Eigen::Vector2d::Zero(), edge_sigma = Eigen::Vector2d::Zero();
      Eigen::Vector2d arc_centre = Eigen::Vector2d::Zero(), arc_sigma = Eigen::Vector2d::Zero();
      double width = 0.0;
      if (params.edges && !coarse && have_image &&
          fitEdges(image, b.rim, whole ? b.centroid : conic, rx * equal_area, ry * equal_area, whole, &edge_centre,
                   &edge_sigma, &width))
      {
        m.edge_width_px[cam] = width;
        m.variance_ratio[cam] = whole ? kEdgeVarianceRatio : kEdgePartialVarianceRatio;
        centre = edge_centre;
        sigma = edge_sigma;
      }
      else if (!whole && fitVisibleArc(b.rim, uv, rx * equal_area, ry * equal_area, &arc_centre, &arc_sigma) &&
               (clipped || arc_sigma.squaredNorm() < sigma.squaredNorm()))
      {
        centre = arc_centre;
        sigma = arc_sigma;
      }
      else if (clipped)
      {
        ok = false;
        break;
      }
      if (have_image && !coarse)
      {
        m.outline_support[cam] =
            outlineSupport(image, bits, sp.color_bit, centre, rx * equal_area, ry * equal_area, occluders);
      }
      m.uv[cam] = centre - (conic - setup.rig.project(cam, p));
      m.sigma_px[cam] = sigma;
      // A floor: a blob is never located better than its pixels' own quantization allows.
      m.sigma_px[cam] = m.sigma_px[cam].cwiseMax(0.02);
    }
    if (ok)
    {
      if (m.edge_width_px[0] > 0.0 && m.edge_width_px[1] > 0.0)
      {
        m.camera_correlation = kEdgeCameraCorrelation;
      }
      out.push_back(m);
    }
  }
  return out;
}

bool leavesDroppedBallInView(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& pose,
                             const std::vector<int>& kept)
{
  const std::size_t ns = setup.spheres.size();
  const auto is_kept = [&](std::size_t i)
  { return std::find(kept.begin(), kept.end(), static_cast<int>(i)) != kept.end(); };
  if (kept.size() >= ns)
  {
    return false;
  }
  for (int cam = 0; cam < 2; ++cam)
  {
    const cv::Mat& bits = labels[cam].bits;
    if (bits.empty())
    {
      continue;
    }
    std::vector<Eigen::Vector3d> disc;
    std::vector<double> range;
    sphereDiscs(setup, pose, cam, &disc, &range);
    // Only the kept balls can hide a dropped one here: the other dropped ones are out of the discs' view.
    std::vector<Eigen::Vector3d> shown = disc, nearer;
    for (std::size_t i = 0; i < ns; ++i)
    {
      shown[i].z() = is_kept(i) ? disc[i].z() : -1.0;
    }
    for (std::size_t j = 0; j < ns; ++j)
    {
      if (is_kept(j) || disc[j].z() <= 0.0)
      {
        continue;
      }
      // The kept balls nearer the camera whose discs overlap this one's, each with its anti-aliased rim.
      shown[j].z() = disc[j].z();
      detail::discsInFront(shown, range, j, &nearer);
      shown[j].z() = -1.0;
      for (Eigen::Vector3d& n : nearer)
      {
        n.z() += kNearerRimPx;
      }
      if (nearer.empty())
      {
        continue;
      }
      // The disc's pixels (centres at integer coordinates) outside the nearer discs, and those of its colour.
      const Eigen::Vector2d uj = disc[j].head<2>();
      const double rj = disc[j].z();
      const std::uint8_t bit = setup.spheres[j].color_bit;
      int in_view = 0, coloured = 0;
      const int x0 = std::max(0, static_cast<int>(std::floor(uj.x() - rj))),
                x1 = std::min(bits.cols - 1, static_cast<int>(std::ceil(uj.x() + rj)));
      const int y0 = std::max(0, static_cast<int>(std::floor(uj.y() - rj))),
                y1 = std::min(bits.rows - 1, static_cast<int>(std::ceil(uj.y() + rj)));
      for (int y = y0; y <= y1; ++y)
      {
        const std::uint8_t* row = bits.ptr<std::uint8_t>(y);
        for (int x = x0; x <= x1; ++x)
        {
          const Eigen::Vector2d q(x, y);
          if ((q - uj).norm() > rj ||
              std::any_of(nearer.begin(), nearer.end(),
                          [&](const Eigen::Vector3d& n) { return (q - n.head<2>()).norm() < n.z(); }))
          {
            continue;
          }
          ++in_view;
          coloured += (row[x] & bit) != 0 ? 1 : 0;
        }
      }
      const double area = M_PI * rj * rj;
      if (in_view >= std::max<double>(kInViewMinPixels, kInViewLow * area) && in_view <= kInViewHigh * area &&
          coloured < kInViewColourShare * in_view)
      {
        return true;
      }
    }
  }
  return false;
}

int evidenceSpheres(const std::vector<SphereMeasurement>& kept, double min_outline_support)
{
  const bool clear = std::all_of(kept.begin(), kept.end(),
                                 [&](const SphereMeasurement& m) {
                                   return std::min(m.outline_support[0], m.outline_support[1]) >= min_outline_support;
                                 });
  return static_cast<int>(
      std::count_if(kept.begin(), kept.end(), [&](const SphereMeasurement& m) { return !m.merged || clear; }));
}

}  // namespace stereo_ga_pose
