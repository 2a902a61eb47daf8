#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "stereo_ga_pose/core/refinement.h"

namespace stereo_ga_pose
{
namespace
{
// The start of the fit: the rigid alignment (Kabsch) of the model's centres to the measured ones triangulated.
// Closed form, so a GA pose tens of degrees off still starts the Gauss-Newton steps near the optimum; `fallback`
// where it is not finite.
Pose kabschStart(const StereoRig& rig, const std::vector<SphereMeasurement>& m, const Pose& fallback)
{
  Eigen::Matrix3Xd src(3, m.size()), dst(3, m.size());
  for (std::size_t j = 0; j < m.size(); ++j)
  {
    src.col(static_cast<Eigen::Index>(j)) = m[j].center;
    dst.col(static_cast<Eigen::Index>(j)) = rig.triangulate(m[j].uv[0], m[j].uv[1]);
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
  if (!T.allFinite())
  {
    return fallback;
  }
  Pose p;
  p.q = Eigen::Quaterniond(Eigen::Matrix3d(T.topLeftCorner<3, 3>())).normalized();
  p.t = T.topRightCorner<3, 1>();
  return p;
}

// One Gauss-Newton solve of the weighted reprojection problem from `pose`; false if it is singular or not finite.
bool solveReprojection(const StereoRig& rig, const std::vector<SphereMeasurement>& m, Pose* pose)
{
  constexpr int kSteps = 8;
  for (int step = 0; step < kSteps; ++step)
  {
    const ReprojectionSystem s = reprojectionSystem(rig, m, *pose);
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(s.H);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
    {
      return false;
    }
    const Eigen::Matrix<double, 6, 1> d = -ldlt.solve(s.g);
    if (!d.allFinite())
    {
      return false;
    }
    pose->t += d.head<3>();
    const double angle = d.tail<3>().norm();
    if (angle > 0.0)
    {
      pose->q = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, d.tail<3>() / angle)) * pose->q).normalized();
    }
    if (d.head<3>().norm() < 1e-8 && angle < 1e-8)
    {
      break;
    }
  }
  return true;
}
}  // namespace

ReprojectionSystem reprojectionSystem(const StereoRig& rig, const std::vector<SphereMeasurement>& m, const Pose& pose)
{
  ReprojectionSystem s;
  const Eigen::Matrix3d R = pose.q.normalized().toRotationMatrix();
  constexpr double h = 1e-6;  // metres: the forward difference of the projection
  for (const SphereMeasurement& sm : m)
  {
    const Eigen::Vector3d q = R * sm.center;
    const Eigen::Vector3d p = q + pose.t;
    Eigen::Matrix<double, 3, 6> dp;  // d p / d(dt, dtheta): [I, -[q]x]
    dp.leftCols<3>().setIdentity();
    dp.rightCols<3>() << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;
    Eigen::Matrix<double, 2, 6> J[2];
    Eigen::Vector2d r[2];
    for (int cam = 0; cam < 2; ++cam)
    {
      const Eigen::Vector2d uv = rig.project(cam, p);
      Eigen::Matrix<double, 2, 3> dpi;
      for (int a = 0; a < 3; ++a)
      {
        Eigen::Vector3d pa = p;
        pa[a] += h;
        dpi.col(a) = (rig.project(cam, pa) - uv) / h;
      }
      J[cam] = dpi * dp;
      r[cam] = uv - sm.uv[cam];
    }
    // Per image axis, the ball's two measurements (left, right). The fit weighs them as independent, W = diag(1 /
    // sigma^2); their errors' covariance S has the correlation camera_correlation, which the sandwich's middle,
    // sum J^T W S W J, carries into the pose's covariance (not into the fit: weighting by it moved the fitted
    // poses further from the truth on renders).
    const double rho = std::min(0.95, std::max(0.0, sm.camera_correlation));
    for (int axis = 0; axis < 2; ++axis)
    {
      const double s0 = sm.sigma_px[0][axis], s1 = sm.sigma_px[1][axis];
      const Eigen::Vector2d w(1.0 / (s0 * s0), 1.0 / (s1 * s1));
      Eigen::Matrix2d S;
      const double e0 = s0 * std::sqrt(sm.variance_ratio[0]), e1 = s1 * std::sqrt(sm.variance_ratio[1]);
      S << e0 * e0, rho * e0 * e1, rho * e0 * e1, e1 * e1;
      Eigen::Matrix<double, 2, 6> Ja;
      Ja.row(0) = J[0].row(axis);
      Ja.row(1) = J[1].row(axis);
      const Eigen::Vector2d ra(r[0][axis], r[1][axis]);
      const Eigen::Matrix<double, 6, 2> JtW = Ja.transpose() * w.asDiagonal();
      s.H += JtW * Ja;
      s.meat += JtW * S * JtW.transpose();
      s.g += JtW * ra;
      s.chi2 += ra.dot(w.cwiseProduct(ra));
      (axis == 0 ? s.common_u : s.common_v) += JtW * Eigen::Vector2d(1.0, 1.0);
      if (axis == 0)
      {
        s.common_disparity += JtW.col(0);
      }
    }
    s.residuals += 4;
  }
  return s;
}

namespace
{
// The reprojection fit of `m` from `start` (Kabsch first); each sphere's miss across the line of sight, in metres
// at its depth, in the worse of the two images: the worst sphere, its miss, and the sum of the squared misses over
// both images. False where the fit fails.
bool fitAndMiss(const StereoRig& rig, const std::vector<SphereMeasurement>& m, const Pose& start, Pose* fit,
                std::size_t* worst, double* worst_m, double* sum_m2)
{
  *fit = kabschStart(rig, m, start);
  if (!solveReprojection(rig, m, fit) || !fit->t.allFinite())
  {
    return false;
  }
  *worst_m = -1.0;
  *sum_m2 = 0.0;
  for (std::size_t j = 0; j < m.size(); ++j)
  {
    const Eigen::Vector3d p = fit->apply(m[j].center);
    double miss = 0.0;
    for (int cam = 0; cam < 2; ++cam)
    {
      double depth = 0.0;
      const double metres = (rig.project(cam, p, &depth) - m[j].uv[cam]).norm() * depth / rig.fx(cam);
      miss = std::max(miss, metres);
      *sum_m2 += metres * metres;
    }
    if (miss > *worst_m)
    {
      *worst_m = miss;
      *worst = j;
    }
  }
  return true;
}
}  // namespace

namespace detail
{
bool fitConsistent(const StereoRig& rig, std::vector<SphereMeasurement>* measurements, const Pose& start,
                   double max_residual_m, Pose* fit, double* rms_m)
{
  std::vector<SphereMeasurement>& m = *measurements;
  for (;;)
  {
    if (m.size() < 3)
    {
      return false;  // too few spheres seen cleanly: the pose would be ill-posed
    }
    double worst_m = 0.0, sum_m2 = 0.0;
    std::size_t worst = 0;
    if (!fitAndMiss(rig, m, start, fit, &worst, &worst_m, &sum_m2))
    {
      return false;
    }
    if (worst_m <= max_residual_m)
    {
      *rms_m = std::sqrt(sum_m2 / (2.0 * m.size()));
      return true;
    }
    // Which sphere to drop: the one whose absence leaves the others' worst miss smallest. The worst miss of the
    // fit with every sphere need not be the wrong one: a ball half hidden by a nearer one has its blob's centre
    // pulled off, pulls the fit with it, and a right sphere may then miss more. With three left, any drop fails.
    std::size_t drop = worst;
    if (m.size() > 3)
    {
      double best_m = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < m.size(); ++j)
      {
        std::vector<SphereMeasurement> rest = m;
        rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(j));
        Pose f;
        std::size_t w = 0;
        double miss = 0.0, s2 = 0.0;
        if (fitAndMiss(rig, rest, start, &f, &w, &miss, &s2) && miss < best_m)
        {
          best_m = miss;
          drop = j;
        }
      }
    }
    m.erase(m.begin() + static_cast<std::ptrdiff_t>(drop));
  }
}
}  // namespace detail

RefineResult refinePose(const EvaluationSetup& setup, const StereoFrame& frame, const Pose& start,
                        const RefineParams& params)
{
  RefineResult res;
  res.pose = start;
  Pose pose = start;
  std::vector<SphereMeasurement> m;
  // The passes before the last bring the pose near by the blobs' centroids; the last one measures the outlines'
  // sub-pixel edges (refine.edges) at that pose, which is where their rays are radial, at a third of the cost.
  for (int it = 0; it < params.iterations; ++it)
  {
    m = measureSpheres(setup, frame, pose, params, it + 1 < params.iterations);
    Pose fit;
    if (!detail::fitConsistent(setup.rig, &m, pose, params.max_residual_m, &fit, &res.rms_m))
    {
      return res;
    }
    pose = fit;
  }
  res.pose = pose;
  res.ok = true;
  res.spheres_used = static_cast<int>(m.size());
  for (const SphereMeasurement& sm : m)
  {
    res.spheres_kept.push_back(sm.sphere);
  }
  res.measurements = std::move(m);
  return res;
}

}  // namespace stereo_ga_pose
