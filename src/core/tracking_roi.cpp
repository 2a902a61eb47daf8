#include "stereo_ga_pose/core/tracking_roi.h"

#include <algorithm>
#include <cmath>

namespace stereo_ga_pose
{
namespace
{
// A raw camera is turned and its lens bends lines, so the tangent bound below does not hold. The ball's
// silhouette, a circle of radius reach * d / sqrt(d^2 - reach^2) about its centre across the line of sight,
// is projected through the lens at 64 points instead; barrel or pincushion, the lens maps the disc's border
// onto the image region's border, so the box of those points (plus 3 px) holds the region.
cv::Rect rawRegion(const StereoRig& rig, int cam, const Eigen::Vector3d& centre, double reach, const cv::Rect& full)
{
  const Eigen::Vector3d view = centre - rig.centre(cam);
  const double d = view.norm();
  if (!(d > reach * 1.05))
  {
    return full;
  }
  const double rho = reach * d / std::sqrt(d * d - reach * reach);
  const Eigen::Vector3d n = view / d;
  const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (int k = 0; k < 64; ++k)
  {
    const double phi = 2.0 * M_PI * k / 64.0;
    double depth = 0.0;
    const Eigen::Vector2d uv = rig.project(cam, centre + rho * (std::cos(phi) * a + std::sin(phi) * b), &depth);
    if (!(depth > 0.0) || !uv.allFinite() || std::abs(uv.x()) > 1e6 || std::abs(uv.y()) > 1e6)
    {
      return full;
    }
    u0 = std::min(u0, uv.x());
    u1 = std::max(u1, uv.x());
    v0 = std::min(v0, uv.y());
    v1 = std::max(v1, uv.y());
  }
  const cv::Rect box(static_cast<int>(std::floor(u0)) - 3, static_cast<int>(std::floor(v0)) - 3,
                     static_cast<int>(std::ceil(u1 - u0)) + 7, static_cast<int>(std::ceil(v1 - v0)) + 7);
  return box & full;
}
}  // namespace

cv::Rect trackingRegion(const StereoRig& rig, int cam, const ObjectModel& model, const EstimatorParams& params,
                        const Pose& last)
{
  const CameraCalibration& c = rig.camera(cam);
  const cv::Rect full(0, 0, c.width, c.height);
  // Every evaluation point of a tracked pose lies within `reach` of the last position: the origin moves at
  // most w * sqrt(3) (the box corner), and a point sits at most |centre| + outer radius * R_px from the
  // origin, where the outer radius in metres is at most outer_radius * R * d / sqrt(d^2 - R^2) <= 2 R *
  // outer_radius whenever d >= 1.16 R (nearer, the sphere fills the view and no bound helps).
  double max_outer = params.refine.window_scale;
  for (double r : model.sampling.outer_radii)
  {
    max_outer = std::max(max_outer, r);
  }
  double reach = 0.0;
  for (const auto& s : model.spheres)
  {
    reach = std::max(reach, s.center.norm() + 2.0 * max_outer * s.radius);
  }
  reach += params.tracking.position_window_m * std::sqrt(3.0);
  if (rig.isRaw())
  {
    return rawRegion(rig, cam, last.t, reach, full);
  }
  // The image of that ball, axis by axis: u depends on x/z only, so the ball's u-range is bounded by the
  // tangents from the optical centre to its disc in the x-z plane (likewise v with y-z).
  const Eigen::Vector3d C = last.t - rig.centre(cam);
  const auto range = [&](double a, double z, double f, double cc, double* lo, double* hi)
  {
    const double d = std::hypot(a, z);
    if (!(d > reach * 1.01) || !(z > 0.0))
    {
      return false;
    }
    const double mid = std::atan2(a, z), half = std::asin(reach / d);
    if (mid - half <= -M_PI / 2 + 1e-3 || mid + half >= M_PI / 2 - 1e-3)
    {
      return false;
    }
    *lo = cc + f * std::tan(mid - half);
    *hi = cc + f * std::tan(mid + half);
    return true;
  };
  double u0, u1, v0, v1;
  if (!range(C.x(), C.z(), rig.fx(cam), rig.cx(cam), &u0, &u1) ||
      !range(C.y(), C.z(), rig.fy(cam), rig.cy(cam), &v0, &v1))
  {
    return full;  // the region reaches beside or behind the camera: no useful bound
  }
  const cv::Rect box(static_cast<int>(std::floor(u0)) - 2, static_cast<int>(std::floor(v0)) - 2,
                     static_cast<int>(std::ceil(u1 - u0)) + 5, static_cast<int>(std::ceil(v1 - v0)) + 5);
  return box & full;
}

}  // namespace stereo_ga_pose
