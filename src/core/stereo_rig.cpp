#include "stereo_ga_pose/core/stereo_rig.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "matrix_util.h"
#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
using detail::rowMajor3;

StereoRig::StereoRig(const CameraCalibration& left, const CameraCalibration& right)
{
  left.validate("left camera");
  right.validate("right camera");
  cams_ = {left, right};
  for (int i = 0; i < 2; ++i)
  {
    const auto& P = cams_[i].P;
    Eigen::Matrix3d M;
    M << P[0], P[1], P[2], P[4], P[5], P[6], P[8], P[9], P[10];
    const Eigen::Vector3d p4(P[3], P[7], P[11]);
    centres_[i] = -M.inverse() * p4;
  }
  baseline_ = -right.P[3] / right.P[0];
  if (!(std::abs(baseline_) > 1e-6) || !std::isfinite(baseline_))
  {
    throw ConfigError("right camera: projection_matrix P[0][3] must be -fx * baseline (non-zero) for a stereo pair");
  }
  if (baseline_ < 0.0)
  {
    std::ostringstream os;
    os << "right camera: projection_matrix P[0][3] = " << right.P[3] << " puts the right camera " << -baseline_
       << " m to the LEFT of the left one; P[0][3] must be -fx * baseline < 0 (are the cameras swapped?)";
    throw ConfigError(os.str());
  }
  if (left.P[3] != 0.0 || left.P[7] != 0.0)
  {
    throw ConfigError("left camera: projection_matrix translation column must be zero (left is the reference)");
  }
  rect_ = rowMajor3(left.R.data());
  for (int i = 0; i < 2; ++i)
  {
    const auto& P = cams_[i].P;
    intrinsics_[i] = {P[0], P[5], P[2], P[6]};
    term_[i] = P;
    term_scale_[i] = {P[0], P[5]};
  }
  // The right camera in the left camera's optical frame: p_rect_right = p_rect_left + t_rect, with
  // p_rect = R p_camera in each camera.
  const Eigen::Vector3d t_rect = -centres_[1];
  extrinsics_.R = rowMajor3(right.R.data()).transpose() * rect_;
  extrinsics_.t = rowMajor3(right.R.data()).transpose() * t_rect;
}

StereoRig StereoRig::raw(const CameraCalibration& left, const CameraCalibration& right, const RigExtrinsics* given)
{
  left.validateRaw("left camera");
  right.validateRaw("right camera");
  StereoRig rig;
  rig.raw_ = true;
  rig.cams_ = {left, right};
  RigExtrinsics e;
  if (given)
  {
    e = *given;
  }
  else
  {
    // The stereo calibration: rectified frames differ by the baseline, p_rr = p_rl + t_rect, with
    // p_rl = R_left p_left and p_rr = R_right p_right, t_rect = P_right's K'^-1 (P[0][3], P[1][3], P[2][3]).
    const auto& P = right.P;
    const Eigen::Vector3d t_rect((P[3] - P[2] * P[11]) / P[0], (P[7] - P[6] * P[11]) / P[5], P[11]);
    e.R = rowMajor3(right.R.data()).transpose() * rowMajor3(left.R.data());
    e.t = rowMajor3(right.R.data()).transpose() * t_rect;
  }
  rig.finishRaw(e);
  return rig;
}

void StereoRig::finishRaw(const RigExtrinsics& e)
{
  extrinsics_ = e;
  const Eigen::Matrix3d Rs[2] = {Eigen::Matrix3d::Identity(), e.R};
  const Eigen::Vector3d ts[2] = {Eigen::Vector3d::Zero(), e.t};
  for (int i = 0; i < 2; ++i)
  {
    const CameraCalibration& c = cams_[i];
    intrinsics_[i] = {c.K[0], c.K[4], c.K[2], c.K[5]};
    for (int r = 0; r < 3; ++r)
    {
      for (int k = 0; k < 3; ++k)
      {
        term_[i][4 * r + k] = Rs[i](r, k);
      }
      term_[i][4 * r + 3] = ts[i](r);
    }
    term_scale_[i] = {1.0, 1.0};
    centres_[i] = -Rs[i].transpose() * ts[i];
    distortion_[i] = Distortion::fromCalibration(c, i == 0 ? "left camera" : "right camera");
    const Distortion& d = distortion_[i];
    PointDistortion& pd = point_distortion_[i];
    pd.model = d.model == Distortion::Model::kEquidistant ? 1 : 0;
    const auto f = [](double v) { return static_cast<float>(v); };
    if (pd.model == 1)
    {
      pd.k1 = f(d.k[0]);
      pd.k2 = f(d.k[1]);
      pd.k3 = f(d.k[2]);
      pd.k4 = f(d.k[3]);
    }
    else
    {
      pd.k1 = f(d.k[0]);
      pd.k2 = f(d.k[1]);
      pd.p1 = f(d.k[2]);
      pd.p2 = f(d.k[3]);
      pd.k3 = f(d.k[4]);
      pd.k4 = f(d.k[5]);
      pd.k5 = f(d.k[6]);
      pd.k6 = f(d.k[7]);
      pd.rational = d.k[5] != 0.0 || d.k[6] != 0.0 || d.k[7] != 0.0;
    }
    pd.fx = f(c.K[0]);
    pd.skew = f(c.K[1]);
    pd.fy = f(c.K[4]);
    pd.cu = f(c.K[2] + 0.5);
    pd.cv = f(c.K[5] + 0.5);
  }
  baseline_ = centres_[1].norm();
  if (!(baseline_ > 1e-6) || !std::isfinite(baseline_))
  {
    throw ConfigError(
        "right camera: the baseline (distance between the optical centres) is zero: the extrinsics "
        "give no stereo pair");
  }
  if (!(centres_[1].x() > 0.0))
  {
    std::ostringstream os;
    os << "right camera: the extrinsics put the right camera's optical centre at x = " << centres_[1].x()
       << " m in the left camera's frame; it must be to the right (x > 0): are the cameras swapped, or is the "
       << "transform inverted (p_right = R p_left + t)?";
    throw ConfigError(os.str());
  }
}

namespace
{
Pose turned(const Eigen::Matrix3d& R, const Pose& p)
{
  Pose out;
  out.t = R * p.t;
  out.q = Eigen::Quaterniond(R * p.q.normalized().toRotationMatrix()).normalized();
  return out;
}
}  // namespace

Pose StereoRig::toCameraFrame(const Pose& p) const { return raw_ ? p : turned(rect_.transpose(), p); }

Pose StereoRig::fromCameraFrame(const Pose& p) const { return raw_ ? p : turned(rect_, p); }

Eigen::Vector2d StereoRig::project(int i, const Eigen::Vector3d& p, double* depth) const
{
  const auto& M = term_[i];  // P for rectified input, [R_i | t_i] for raw
  const double x = M[0] * p.x() + M[1] * p.y() + M[2] * p.z() + M[3];
  const double y = M[4] * p.x() + M[5] * p.y() + M[6] * p.z() + M[7];
  const double w = M[8] * p.x() + M[9] * p.y() + M[10] * p.z() + M[11];
  if (depth)
  {
    *depth = w;
  }
  const Eigen::Vector2d uv(x / w, y / w);
  return raw_ ? pixelFromNormalized(i, uv) : uv;
}

Eigen::Vector2d StereoRig::pixelFromNormalized(int i, const Eigen::Vector2d& ideal) const
{
  const Eigen::Vector2d d = distortion_[i].apply(ideal);
  const auto& K = cams_[i].K;
  return Eigen::Vector2d(K[0] * d.x() + K[1] * d.y() + K[2], K[4] * d.y() + K[5]);
}

bool StereoRig::normalizedFromPixel(int i, const Eigen::Vector2d& uv, Eigen::Vector2d* ideal) const
{
  const auto& K = cams_[i].K;
  const double yd = (uv.y() - K[5]) / K[4];
  return distortion_[i].undistort(Eigen::Vector2d((uv.x() - K[2] - K[1] * yd) / K[0], yd), ideal);
}

bool StereoRig::sphereTerm(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv, double* rx,
                           double* ry) const
{
  // The term matrix is P for rectified input: this is exactly the projection of project(), kept in this
  // scalar order because the device kernels repeat it operation by operation.
  const auto& M = term_[i];
  const double x = M[0] * p.x() + M[1] * p.y() + M[2] * p.z() + M[3];
  const double y = M[4] * p.x() + M[5] * p.y() + M[6] * p.z() + M[7];
  const double depth = M[8] * p.x() + M[9] * p.y() + M[10] * p.z() + M[11];
  const Eigen::Vector2d c(x / depth, y / depth);
  const double dx = p.x() - centres_[i].x(), dy = p.y() - centres_[i].y(), dz = p.z() - centres_[i].z();
  const double d2 = dx * dx + dy * dy + dz * dz;  // scalar order, mirrored by the device kernels
  const double r2 = radius * radius;
  if (!(depth > radius) || !(d2 > r2))
  {
    return false;
  }
  const double k = radius / std::sqrt(d2 - r2);
  *uv = c;
  *rx = term_scale_[i][0] * k;
  *ry = term_scale_[i][1] * k;
  return true;
}

bool StereoRig::silhouetteCentre(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv) const
{
  // The camera frame: raw input's term matrix is [R_i | t_i]; rectified cameras share the search frame's axes.
  Eigen::Vector3d c = p - centres_[i];
  if (raw_)
  {
    const auto& M = term_[i];
    c = Eigen::Vector3d(M[0] * p.x() + M[1] * p.y() + M[2] * p.z() + M[3],
                        M[4] * p.x() + M[5] * p.y() + M[6] * p.z() + M[7],
                        M[8] * p.x() + M[9] * p.y() + M[10] * p.z() + M[11]);
  }
  const double den = c.z() * c.z() - radius * radius;
  if (!(c.z() > radius) || !(den > 0.0) || !c.allFinite())
  {
    return false;
  }
  if (!raw_)
  {
    const Eigen::Vector2d m = c.head<2>() * (c.z() / den);
    *uv = Eigen::Vector2d(fx(i) * m.x() + cx(i), fy(i) * m.y() + cy(i));
    return uv->allFinite();
  }
  // Through a lens the image is no longer an ellipse and its pixel centroid is not the lens image of the
  // conic's centre (the lens curves it and stretches one side more than the other): the centroid of the
  // polygon that the silhouette's tangent rays make in pixels.
  constexpr int kSides = 16;
  const double d = c.norm(), sin_a = radius / d, cos_a = std::sqrt(1.0 - sin_a * sin_a);
  const Eigen::Vector3d axis = c / d;
  const Eigen::Vector3d e1 = axis.cross(std::abs(axis.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
                                 .normalized(),
                        e2 = axis.cross(e1);
  Eigen::Vector2d poly[kSides];
  for (int k = 0; k < kSides; ++k)
  {
    const double phi = 2.0 * M_PI * k / kSides;
    const Eigen::Vector3d ray = cos_a * axis + sin_a * (std::cos(phi) * e1 + std::sin(phi) * e2);
    if (!(ray.z() > 1e-6))
    {
      return false;
    }
    poly[k] = pixelFromNormalized(i, ray.head<2>() / ray.z());
  }
  double area = 0.0;
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (int k = 0; k < kSides; ++k)
  {
    const Eigen::Vector2d& a = poly[k];
    const Eigen::Vector2d& b = poly[(k + 1) % kSides];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area += cross;
    moment += cross * (a + b);
  }
  if (!(std::abs(area) > 1e-12))
  {
    return false;
  }
  *uv = moment / (3.0 * area);
  return uv->allFinite();
}

bool StereoRig::projectSphere(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv, double* rx,
                              double* ry) const
{
  Eigen::Vector2d c;
  double kx = 0.0, ky = 0.0;
  if (!sphereTerm(i, p, radius, &c, &kx, &ky))
  {
    return false;
  }
  if (!raw_)
  {
    *uv = c;
    *rx = kx;
    *ry = ky;
    return true;
  }
  const auto pixel = [&](const Eigen::Vector2d& n) { return pixelFromNormalized(i, n); };
  *uv = pixel(c);
  *rx = (pixel(c + Eigen::Vector2d(kx, 0.0)) - pixel(c - Eigen::Vector2d(kx, 0.0))).norm() / 2.0;
  *ry = (pixel(c + Eigen::Vector2d(0.0, ky)) - pixel(c - Eigen::Vector2d(0.0, ky))).norm() / 2.0;
  return std::isfinite(*rx) && std::isfinite(*ry);
}

Eigen::Vector3d StereoRig::triangulate(const Eigen::Vector2d& uvl, const Eigen::Vector2d& uvr) const
{
  Eigen::Matrix4d A;
  Eigen::Vector2d uv[2] = {uvl, uvr};
  for (int i = 0; i < 2 && raw_; ++i)
  {
    // Raw pixels to ideal normalized coordinates, then the DLT with [R_i | t_i].
    if (!normalizedFromPixel(i, uv[i], &uv[i]))
    {
      return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  for (int i = 0; i < 2; ++i)
  {
    const auto& P = term_[i];
    for (int c = 0; c < 4; ++c)
    {
      A(2 * i, c) = uv[i].x() * P[8 + c] - P[c];
      A(2 * i + 1, c) = uv[i].y() * P[8 + c] - P[4 + c];
    }
  }
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  return X.head<3>() / X(3);
}

}  // namespace stereo_ga_pose
