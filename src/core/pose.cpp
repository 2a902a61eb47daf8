#include "stereo_ga_pose/core/pose.h"

#include <algorithm>
#include <cmath>

#include "sgp_ga.h"

namespace stereo_ga_pose
{
Eigen::Quaterniond Pose::quaternionFromVectorPart(const Eigen::Vector3d& n)
{
  const double n2 = n.squaredNorm();
  if (n2 >= 1.0)
  {
    const Eigen::Vector3d u = n / std::sqrt(n2);
    return Eigen::Quaterniond(0.0, u.x(), u.y(), u.z());
  }
  return Eigen::Quaterniond(std::sqrt(1.0 - n2), n.x(), n.y(), n.z());
}

Eigen::Matrix3d Pose::rotationMatrix() const
{
  const double qq[4] = {q.w(), q.x(), q.y(), q.z()};
  double r[9];
  sgp_quat_matrix(qq, r);
  Eigen::Matrix3d R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return R;
}

Eigen::Vector3d Pose::vectorPart(const Eigen::Quaterniond& q)
{
  const Eigen::Quaterniond u = q.normalized();
  return u.w() < 0.0 ? Eigen::Vector3d(-u.vec()) : Eigen::Vector3d(u.vec());
}

double rotationDistance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b)
{
  const double d = std::abs(a.normalized().dot(b.normalized()));
  return 2.0 * std::acos(std::min(1.0, d));
}

}  // namespace stereo_ga_pose
