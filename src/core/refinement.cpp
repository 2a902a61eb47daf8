#include "stereo_ga_pose/core/refinement.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace stereo_ga_pose
{
namespace
{
// Centroid of the pixels carrying `bit` inside the ellipse (u, v, wx, wy); returns the pixel count.
int blobCentroid(const cv::Mat& bits, std::uint8_t bit, const Eigen::Vector2d& uv, double wx, double wy,
                 Eigen::Vector2d* centroid)
{
  // Clamped in double before any conversion: a window far outside the image (or not finite) must not
  // overflow the int cast.
  if (!uv.allFinite() || !std::isfinite(wx) || !std::isfinite(wy) || !(wx > 0.0) || !(wy > 0.0))
  {
    return 0;
  }
  const auto clampTo = [](double x, int hi) { return static_cast<int>(std::min(std::max(x, -1.0), hi + 1.0)); };
  const int u0 = std::max(0, clampTo(std::floor(uv.x() - wx), bits.cols));
  const int u1 = std::min(bits.cols - 1, clampTo(std::ceil(uv.x() + wx), bits.cols));
  const int v0 = std::max(0, clampTo(std::floor(uv.y() - wy), bits.rows));
  const int v1 = std::min(bits.rows - 1, clampTo(std::ceil(uv.y() + wy), bits.rows));
  double su = 0.0, sv = 0.0;
  int n = 0;
  for (int v = v0; v <= v1; ++v)
  {
    const std::uint8_t* row = bits.ptr<std::uint8_t>(v);
    const double dv = (v - uv.y()) / wy;
    for (int u = u0; u <= u1; ++u)
    {
      const double du = (u - uv.x()) / wx;
      if ((row[u] & bit) && du * du + dv * dv <= 1.0)
      {
        su += u;
        sv += v;
        ++n;
      }
    }
  }
  if (n > 0)
  {
    *centroid = Eigen::Vector2d(su / n, sv / n);
  }
  return n;
}
}  // namespace

RefineResult refineByCentroids(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& start,
                               const RefineParams& params)
{
  RefineResult res;
  res.pose = start;
  Pose pose = start;
  for (int it = 0; it < params.iterations; ++it)
  {
    Eigen::Matrix3Xd src(3, setup.spheres.size()), dst(3, setup.spheres.size());
    std::vector<int> index;  // sphere of each column
    int used = 0;
    for (std::size_t k = 0; k < setup.spheres.size(); ++k)
    {
      const auto& sp = setup.spheres[k];
      const Eigen::Vector3d p = pose.apply(sp.center);
      Eigen::Vector2d centroid[2];
      bool ok = true;
      for (int cam = 0; cam < 2 && ok; ++cam)
      {
        Eigen::Vector2d uv;
        double rx, ry;
        if (!setup.rig.projectSphere(cam, p, sp.radius, &uv, &rx, &ry) || rx < 1.0 || ry < 1.0)
        {
          ok = false;
          break;
        }
        const int n = blobCentroid(labels[cam].bits, sp.color_bit, uv, params.window_scale * rx,
                                   params.window_scale * ry, &centroid[cam]);
        const double ratio = n / (M_PI * rx * ry);
        ok = ratio >= params.min_area_ratio && ratio <= params.max_area_ratio;
        // The blob's centroid is its ellipse's centre, displaced from the projection of the sphere's centre
        // (the conic's shift, 1 / (1 - R^2 / z^2), different in each camera, so it biases disparity and depth):
        // take off the shift the current pose predicts, so that triangulation sees the centres' projections.
        Eigen::Vector2d conic;
        if (ok && setup.rig.silhouetteCentre(cam, p, sp.radius, &conic))
        {
          centroid[cam] -= conic - setup.rig.project(cam, p);
        }
      }
      if (ok)
      {
        src.col(used) = sp.center;
        dst.col(used) = setup.rig.triangulate(centroid[0], centroid[1]);
        index.push_back(static_cast<int>(k));
        ++used;
      }
    }
    Eigen::Matrix4d T;
    for (;;)
    {
      if (used < 3)
      {
        return res;  // too few spheres seen cleanly: the rigid fit would be ill-posed
      }
      T = Eigen::umeyama(src.leftCols(used), dst.leftCols(used), false);
      if (!T.allFinite())
      {
        return res;
      }
      const Eigen::Matrix3Xd moved =
          (T.topLeftCorner<3, 3>() * src.leftCols(used)).colwise() + T.topRightCorner<3, 1>();
      const Eigen::VectorXd residual = (moved - dst.leftCols(used)).colwise().norm();
      Eigen::Index worst;
      if (residual.maxCoeff(&worst) <= params.max_residual_m)
      {
        res.rms_m = std::sqrt(residual.squaredNorm() / used);
        break;
      }
      // Drop the worst sphere (swap it to the end) and fit again.
      src.col(worst).swap(src.col(used - 1));
      dst.col(worst).swap(dst.col(used - 1));
      std::swap(index[worst], index[used - 1]);
      --used;
    }
    pose.q = Eigen::Quaterniond(Eigen::Matrix3d(T.topLeftCorner<3, 3>())).normalized();
    pose.t = T.topRightCorner<3, 1>();
    res.spheres_used = used;
    res.spheres_kept.assign(index.begin(), index.begin() + used);
    std::sort(res.spheres_kept.begin(), res.spheres_kept.end());
  }
  res.pose = pose;
  res.ok = true;
  return res;
}

}  // namespace stereo_ga_pose
