#include "stereo_ga_pose/core/uncertainty.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace stereo_ga_pose
{
namespace
{
// The spread of the search's own population near its optimum, plus a quarter pixel of image error turned into
// metres and radians at this depth (a population that converged to one point still has that much doubt).
PoseCovariance populationCovariance(const Candidate& c, const ObjectModel& model, const StereoRig& rig)
{
  PoseCovariance C = PoseCovariance::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < c.population.size(); ++i)
  {
    if (c.population_fitness[i] < c.population_fitness[0] - 0.1)
    {
      break;  // only individuals near the optimum say how well it is determined
    }
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = c.population[i].t - c.pose.t;
    const Eigen::AngleAxisd aa((c.population[i].q * c.pose.q.conjugate()).normalized());
    d.tail<3>() = aa.angle() * aa.axis();
    C += d * d.transpose();
    ++used;
  }
  if (used > 0)
  {
    C /= static_cast<double>(used);
  }
  double extent = 0.0;
  for (const auto& s : model.spheres)
  {
    extent = std::max(extent, s.center.norm());
  }
  const double f = rig.fx(0), z = std::max(c.pose.t.z(), 1e-3), px = 0.25;
  const double s_xy = px * z / f, s_z = px * z * z / (f * std::abs(rig.baseline()));
  const double s_rot = px * z / (f * std::max(extent, 1e-3));
  const double floor[6] = {s_xy, s_xy, s_z, s_rot, s_rot, s_rot};
  for (int i = 0; i < 6; ++i)
  {
    C(i, i) += floor[i] * floor[i];
  }
  return C;
}
}  // namespace

PoseCovariance estimateCovariance(const Candidate& c, const ObjectModel& model, const StereoRig& rig)
{
  if (!c.refined || c.spheres_kept.size() < 3)
  {
    return populationCovariance(c, model, rig);
  }
  // The refined pose is a least-squares rigid fit to the triangulated centres of the spheres it kept. Each
  // centre is a blob centroid seen with about kCentroidPx of error per image axis, i.e. sigma_x = sigma_y =
  // s z / f and sigma_z = s z^2 / (f b) in metres; linearizing p' = p + dt + dtheta x (R c) gives
  // J = [I, -[R c]x] and the pose covariance (sum J^T W J)^-1 over those spheres.
  constexpr double kCentroidPx = 0.15;
  const double f = rig.fx(0), b = std::abs(rig.baseline());
  const Eigen::Matrix3d R = c.pose.q.normalized().toRotationMatrix();
  PoseCovariance H = PoseCovariance::Zero();
  for (int k : c.spheres_kept)
  {
    const Eigen::Vector3d q = R * model.spheres[static_cast<std::size_t>(k)].center;
    const double z = std::max((q + c.pose.t).z(), 1e-3);
    const double sxy = kCentroidPx * z / f, sz = kCentroidPx * z * z / (f * b);
    const Eigen::Vector3d w(1.0 / (sxy * sxy), 1.0 / (sxy * sxy), 1.0 / (sz * sz));
    Eigen::Matrix<double, 3, 6> J;
    J.leftCols<3>().setIdentity();
    J.rightCols<3>() << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;
    H += J.transpose() * w.asDiagonal() * J;
  }
  const Eigen::FullPivLU<PoseCovariance> lu(H);
  return lu.isInvertible() ? PoseCovariance(lu.inverse()) : populationCovariance(c, model, rig);
}

}  // namespace stereo_ga_pose
