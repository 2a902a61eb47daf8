// The paper's fitness (Eq. 1-3): evaluation points inside each projected sphere (inner) and on a ring
// around it (outer), hit counts per camera, and the fitness derived from those integer counts.
#pragma once

#include <Eigen/Core>
#include <cmath>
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

/// File-local functions built on rawPoint / distortToPixel carry this: on x86-64 a clone with FMA instructions,
/// chosen at load time, besides the portable one (where std::fma is a library call, about 1.5 ns each). Same
/// results. (Not on exported functions: callers in other libraries would bind to the clones' local symbols.)
#if defined(__x86_64__) && defined(__GNUC__)
#define SGP_FMA_CLONES __attribute__((target_clones("fma", "default")))
#else
#define SGP_FMA_CLONES
#endif

/// A raw camera's evaluation pattern for one sphere. Distorting every point costs about 25 float operations a
/// point; instead the lens is replaced, over the pattern's extent, by the quadratic in the unit offset (ox, oy)
/// that interpolates distortToPixel at 6 stencil points: the centre, (+-mx, 0), (0, +-my) and (mx, my), with
/// mx, my the largest |offset|. Its error is third order in the pattern's size: against an
/// exact double projection 0.25 % of the points land on another pixel (the issue allows 1 %;
/// RawCamera.EvaluationPointsLandOnTheExactPixel), while a point costs 5 fused multiply-adds a coordinate.
struct RawStencil
{
  float mx = 0, my = 0;                             // stencil half-widths, in offset units
  float ix = 0, iy = 0, ixx = 0, iyy = 0, ixy = 0;  // 1/(2 mx), 1/(2 my), 1/(2 mx^2), 1/(2 my^2), 1/(mx my)
  static RawStencil of(const EvaluationSetup& setup);
};
constexpr int kRawStencilPoints = 6;
/// Stencil point k is at offset (kRawStencilX[k] * mx, kRawStencilY[k] * my).
constexpr float kRawStencilX[kRawStencilPoints] = {0, 1, -1, 0, 0, 1};
constexpr float kRawStencilY[kRawStencilPoints] = {0, 0, 0, 1, -1, 1};

/// The quadratic's coefficients q[0..5] (value, ox, oy, ox^2, ox oy, oy^2) from one coordinate's values f at the
/// stencil points; every kernel repeats these float operations in this order.
inline void rawQuadratic(const float f[kRawStencilPoints], const RawStencil& s, float q[6])
{
  const float sx = f[1] + f[2], sy = f[3] + f[4], c2 = 2.0f * f[0];
  q[0] = f[0];
  q[1] = (f[1] - f[2]) * s.ix;
  q[2] = (f[3] - f[4]) * s.iy;
  q[3] = (sx - c2) * s.ixx;
  q[4] = (((f[5] - f[1]) - f[3]) + f[0]) * s.ixy;  // f5 = q0 + (f1 - f0) + (f3 - f0) + q4 mx my
  q[5] = (sy - c2) * s.iyy;
}

/// One coordinate of a raw camera's evaluation point (with the half pixel: its floor is the nearest pixel): the
/// quadratic factored as q0 + ox (q1 + q3 ox + q4 oy) + oy (q2 + q5 oy), five fused multiply-adds at most four
/// deep.
inline float rawPoint(const float q[6], float ox, float oy)
{
  return std::fma(oy, std::fma(q[5], oy, q[2]), std::fma(ox, std::fma(q[4], oy, std::fma(q[3], ox, q[1])), q[0]));
}

/// Both coordinates' quadratics of one sphere in a raw camera whose term gave the normalized centre (cx, cy) and
/// radii (rx, ry), from the stencil distorted by distortToPixel.
void rawSphereQuadratics(const PointDistortion& d, const RawStencil& s, double cx, double cy, double rx, double ry,
                         float qu[6], float qv[6]);

/// Largest |quadratic - q[0]| over offsets within the stencil: the pattern's reach around its centre, in pixels.
inline float rawReach(const float q[6], const RawStencil& s)
{
  return std::abs(q[1]) * s.mx + std::abs(q[2]) * s.my + std::abs(q[3]) * (s.mx * s.mx) +
         std::abs(q[4]) * (s.mx * s.my) + std::abs(q[5]) * (s.my * s.my);
}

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

/// A raw camera's point: the normalized point (x, y) (rawCoordinate) distorted and through K, in float, with
/// the half pixel so that its floor is the nearest pixel. Fused multiply-adds (std::fma; FMA instructions in the
/// kernels) wherever the formula has a product plus a term.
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
    const float p = std::fma(std::fma(std::fma(std::fma(d.k4, t2, d.k3), t2, d.k2), t2, d.k1), t2, 1.0f);
    const float s = r > 1e-12f ? (th * p) / r : 1.0f;
    xd = x * s;
    yd = y * s;
  }
  else
  {
    float radial = std::fma(std::fma(std::fma(d.k3, r2, d.k2), r2, d.k1), r2, 1.0f);
    if (d.rational)  // a polynomial lens's den is 1 exactly, so kernels may divide by it for every lens
    {
      radial = radial / std::fma(std::fma(std::fma(d.k6, r2, d.k5), r2, d.k4), r2, 1.0f);
    }
    const float xy2 = 2.0f * (x * y);
    xd = std::fma(x, radial, std::fma(d.p1, xy2, d.p2 * std::fma(2.0f, x2, r2)));
    yd = std::fma(y, radial, std::fma(d.p2, xy2, d.p1 * std::fma(2.0f, y2, r2)));
  }
  *u = std::fma(d.fx, xd, std::fma(d.skew, yd, d.cu));
  *v = std::fma(d.fy, yd, d.cv);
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

/// The paper's fitness at `pose` with the background rings of `spheres` (indices) left out of the penalty: their
/// outer points count as misses, neither for nor against. For balls merged with background of their own colour,
/// whose ring is that colour and says nothing of where the ball is (the occlusion rule's floor, with their
/// outlines as the evidence instead).
double fitnessWithoutRings(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& pose,
                           const std::vector<int>& spheres);

}  // namespace stereo_ga_pose
