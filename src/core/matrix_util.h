// Small matrix helpers shared by the calibration and the rig. Internal to the core.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

namespace stereo_ga_pose
{
namespace detail
{
inline Eigen::Matrix3d rowMajor3(const double* d)
{
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d);
}

// R^T R = I within 1e-6 and det +1: what a camera_info R and an extrinsics rotation must be.
inline bool isRotation(const Eigen::Matrix3d& R)
{
  return R.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
         R.determinant() > 0.0;
}
}  // namespace detail
}  // namespace stereo_ga_pose
