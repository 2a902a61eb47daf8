// The paper's fitness (Eq. 1-3): evaluation points inside each projected sphere (inner) and on a ring
// around it (outer), hit counts per camera, and the fitness derived from those integer counts.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
/// Integer counts for one camera. `points` = N_inner + N_outer (all evaluation points of the model,
/// including those that project outside the image, which score r = 0).
struct CameraCounts
{
  std::int32_t inner_hits = 0;
  std::int32_t outer_hits = 0;
  std::int32_t points = 0;
  bool operator==(const CameraCounts& o) const
  {
    return inner_hits == o.inner_hits && outer_hits == o.outer_hits && points == o.points;
  }
};

struct StereoCounts
{
  CameraCounts cam[2];
  bool operator==(const StereoCounts& o) const { return cam[0] == o.cam[0] && cam[1] == o.cam[1]; }
  bool operator!=(const StereoCounts& o) const { return !(*this == o); }
};

/// F_cam = (sum r_in - sum r_out) / (N_in + N_out); fitness = (F_left + F_right) / 2, in [-0.5, 0.5].
double cameraFitness(const CameraCounts& c);
double fitnessFromCounts(const StereoCounts& c);

/// Everything a backend needs besides the label images: the rig, the spheres (centre, radius, colour
/// bit) and the evaluation pattern as unit offsets to be scaled by the projected radius.
struct EvaluationSetup
{
  struct SphereTerm
  {
    Eigen::Vector3d center;
    double radius;
    std::uint8_t color_bit;
  };
  StereoRig rig;
  std::vector<SphereTerm> spheres;
  std::vector<Eigen::Vector2d> inner_offsets;  // unit offsets, multiplied by (rx, ry)
  std::vector<Eigen::Vector2d> outer_offsets;

  static EvaluationSetup build(const ObjectModel& model, const StereoRig& rig);
  int pointsPerCamera() const
  {
    return static_cast<int>(spheres.size() * (inner_offsets.size() + outer_offsets.size()));
  }
};

/// One evaluation point as the reference computes it: for drawing and for tests.
struct EvaluationPoint
{
  int camera;
  int sphere;
  bool inner;
  bool in_image;
  int u, v;  // nearest pixel
  bool hit;  // r
};

/// Where an evaluation point lands, shifted by half a pixel so that its floor is the nearest pixel (pixel
/// centres at integers): (c + r * o) + 0.5 in float, operation by operation, from the double projection of
/// the centre c and radius r and the unit offset o. Every backend repeats exactly these float operations
/// (the CPU kernels 16 lanes at a time, the OpenCL and FPGA kernels per point), so their counts are
/// identical. Float, not double: it halves the SIMD work, and GPUs and FPGA DSPs do it far more cheaply; its
/// rounding (1e-4 px at 640 px) is far below a pixel.
inline float pointCoordinate(double c, double r, double o)
{
  return static_cast<float>(c) + static_cast<float>(r) * static_cast<float>(o) + 0.5f;
}
/// A raw camera's point in the normalized plane before distortion: c + r * o in float (distortToPixel).
inline float rawCoordinate(double c, double r, double o)
{
  return static_cast<float>(c) + static_cast<float>(r) * static_cast<float>(o);
}
/// The pixel of a pointCoordinate: its floor.
inline int pixelOf(float x) { return static_cast<int>(std::floor(x)); }

/// atan for r >= 0 in float, the same operations in the reference and every kernel (no libm: its atanf is not
/// the same on every platform and has no SIMD twin): reduced to |z| <= tan(pi/8), then the Taylor series to
/// z^13 (error below 2e-7 rad, 1e-4 px at f = 600 px).
inline float atanPositive(float r)
{
  const bool big = r > 1.0f;
  const float a = big ? 1.0f / r : r;  // atan(r) = pi/2 - atan(1/r)
  const bool mid = a > 0.41421356f;
  const float z = mid ? (a - 1.0f) / (a + 1.0f) : a;  // atan(a) = pi/4 + atan((a-1)/(a+1))
  const float z2 = z * z;
  float q = 1.0f / 13.0f;  // atan(z) = z + z^3 * (-1/3 + z^2/5 - z^4/7 + ...)
  q = q * z2 - 1.0f / 11.0f;
  q = q * z2 + 1.0f / 9.0f;
  q = q * z2 - 1.0f / 7.0f;
  q = q * z2 + 1.0f / 5.0f;
  q = q * z2 - 1.0f / 3.0f;
  float t = z + (z * z2) * q;
  t = mid ? t + 0.78539816f : t;
  return big ? 1.57079633f - t : t;
}

/// A raw camera's evaluation point: the normalized point (x, y) = (c + r * o) in float (as pointCoordinate,
/// without the half pixel), distorted, through K, plus 0.5 so that the floor is the nearest pixel.
inline void distortToPixel(const PointDistortion& d, float x, float y, float* u, float* v)
{
  float xd, yd;
  const float x2 = x * x, y2 = y * y;
  const float r2 = x2 + y2;
  if (d.model == 1)
  {
    const float r = std::sqrt(r2);
    const float th = atanPositive(r);
    const float t2 = th * th;
    float p = d.k4;
    p = p * t2 + d.k3;
    p = p * t2 + d.k2;
    p = p * t2 + d.k1;
    p = p * t2 + 1.0f;
    const float s = r > 1e-12f ? (th * p) / r : 1.0f;
    xd = x * s;
    yd = y * s;
  }
  else
  {
    float radial = d.k3;
    radial = radial * r2 + d.k2;
    radial = radial * r2 + d.k1;
    radial = radial * r2 + 1.0f;
    if (d.rational)
    {
      float den = d.k6;
      den = den * r2 + d.k5;
      den = den * r2 + d.k4;
      den = den * r2 + 1.0f;
      radial = radial / den;
    }
    const float xy2 = 2.0f * (x * y);
    xd = x * radial + (d.p1 * xy2 + d.p2 * (r2 + 2.0f * x2));
    yd = y * radial + (d.p1 * (r2 + 2.0f * y2) + d.p2 * xy2);
  }
  *u = ((d.fx * xd + d.skew * yd) + d.cx) + 0.5f;
  *v = (d.fy * yd + d.cy) + 0.5f;
}

/// Where one sphere of a pose lands in camera `cam`: the projected centre and radii (StereoRig::sphereTerm:
/// pixels for rectified input, the normalized plane for raw input). Shared by every CPU
/// path so that they compute bit-identical pixel coordinates. Returns false when not in front of the camera.
inline bool projectTerm(const EvaluationSetup& setup, const Eigen::Matrix3d& R, const Pose& pose, std::size_t sphere,
                        int cam, Eigen::Vector2d* uv, double* rx, double* ry)
{
  // Spelled out in scalar order (no library reductions, no FMA on the default x86-64 target), so the device
  // kernels, which repeat these exact operations in double, produce bit-identical coordinates.
  const auto& sp = setup.spheres[sphere];
  const Eigen::Vector3d& c = sp.center;
  const Eigen::Vector3d p(R(0, 0) * c.x() + R(0, 1) * c.y() + R(0, 2) * c.z() + pose.t.x(),
                          R(1, 0) * c.x() + R(1, 1) * c.y() + R(1, 2) * c.z() + pose.t.y(),
                          R(2, 0) * c.x() + R(2, 1) * c.y() + R(2, 2) * c.z() + pose.t.z());
  return setup.rig.sphereTerm(cam, p, sp.radius, uv, rx, ry);
}

/// The reference scoring of one pose: plainly correct, the yardstick for every backend.
StereoCounts countPose(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& pose,
                       std::vector<EvaluationPoint>* points = nullptr);

}  // namespace stereo_ga_pose
