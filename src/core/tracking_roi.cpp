#include "stereo_ga_pose/core/tracking_roi.h"

#include <algorithm>
#include <cmath>

namespace stereo_ga_pose
{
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
  if (!range(C.x(), C.z(), c.fx(), c.cx(), &u0, &u1) || !range(C.y(), C.z(), c.fy(), c.cy(), &v0, &v1))
  {
    return full;  // the region reaches beside or behind the camera: no useful bound
  }
  const cv::Rect box(static_cast<int>(std::floor(u0)) - 2, static_cast<int>(std::floor(v0)) - 2,
                     static_cast<int>(std::ceil(u1 - u0)) + 5, static_cast<int>(std::ceil(v1 - v0)) + 5);
  return box & full;
}

}  // namespace stereo_ga_pose
