// A rigid pose T_camera_object (object frame expressed in the left camera's optical frame) and the
// conversions the search needs between it and the paper's genes (x, y, z, n1, n2, n3).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace stereo_ga_pose
{
struct Pose
{
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return q * p + t; }
  /// The rotation of the normalized q, as every fitness backend (host and device) projects with it: one
  /// formula in kernel/sgp_ga.h, so a pose decoded on a device scores the same counts as on the host.
  Eigen::Matrix3d rotationMatrix() const;

  /// The quaternion from its vector part with w = sqrt(1 - |n|^2) >= 0; |n| > 1 is scaled to the unit
  /// sphere (w = 0), so every gene value decodes to a valid rotation.
  static Eigen::Quaterniond quaternionFromVectorPart(const Eigen::Vector3d& n);
  /// The vector part of q after choosing the sign with w >= 0.
  static Eigen::Vector3d vectorPart(const Eigen::Quaterniond& q);
};

/// Rotation angle (radians) between two orientations.
double rotationDistance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace stereo_ga_pose
