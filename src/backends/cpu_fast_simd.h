// SIMD kernels of the fast CPU backend (internal). Each one repeats the scalar reference's operations (double
// for the projection, float for the point coordinates) in the same order with separate roundings (no
// contraction: the libraries are built with -ffp-contract=off; the one fused multiply-add, rawPoint's, is
// std::fma in the reference and an explicit FMA here), so the results are bit-identical to projectTerm,
// pointCoordinate and rawPoint. The kernels are compiled for their ISA with target
// attributes and chosen at run time.
#pragma once

#include <cstddef>
#include <cstdint>

#include "stereo_ga_pose/core/evaluation.h"

namespace stereo_ga_pose
{
// Hidden: internal to the core library, so its calls go straight to them and not through the PLT.
#pragma GCC visibility push(hidden)
namespace simd
{

/// One camera and four spheres (structure of arrays; padded lanes repeat a real sphere).
struct SphereQuad
{
  double x[4], y[4], z[4], radius[4];
};
struct CameraGeometry
{
  double P[12];  // StereoRig::termMatrix
  double centre[3];
  double scale[2];  // StereoRig::termScale
};
/// Where four spheres of a pose land: centre (u, v), radii (rx, ry); visible[l] is false where the sphere is
/// not in front of the camera (projectTerm returning false).
struct ProjectedQuad
{
  alignas(32) double u[4], v[4], rx[4], ry[4];
  bool visible[4];
  // What scoring reads: the same rounded to float (as pointCoordinate rounds them), and per sphere whether
  // its pattern is wholly inside [1, w-2] x [1, h-2] (kInside), crosses the border (kBorder) or is not seen.
  alignas(16) float fu[4], fv[4], frx[4], fry[4];
  std::uint8_t kind[4];
  // Raw cameras: each sphere's pattern as two quadratics in the offset (rawQuadratic), [coefficient][sphere].
  alignas(16) float qu[6][4], qv[6][4];
};
enum : std::uint8_t
{
  kHidden = 0,
  kBorder = 1,
  kInside = 2
};

/// projectTerm for four spheres at once: R row-major, t the translation.
void projectQuadAvx2(const double R[9], const double t[3], const SphereQuad& s, const CameraGeometry& cam,
                     ProjectedQuad* out);

/// The same for both cameras at once (8 lanes), with the float copies and kinds filled too. `cam_lanes`: 19
/// rows of 8 doubles, P[0..11] (the term matrix), the optical centre, w - 2 and h - 2, then the two radius
/// scales, lanes 0-3 holding the left camera's value and 4-7 the right's; max_o: the largest |offset| in x
/// and y.
void projectQuadPairAvx512(const double R[9], const double t[3], const SphereQuad& s, const double* cam_lanes,
                           const double max_o[2], ProjectedQuad* left, ProjectedQuad* right);

/// Hits of a pattern that lies wholly inside [1, w-2] x [1, h-2]: `n_padded` offsets (a multiple of 16),
/// `in_mask` / `out_mask` one bit per offset (16 per word) saying which are inner and which outer points.
void countInsideAvx2(const std::uint8_t* img, int w, std::uint8_t bit, float cx, float cy, float rx, float ry,
                     const float* ox, const float* oy, const std::uint16_t* in_mask, const std::uint16_t* out_mask,
                     std::size_t n_padded, std::int32_t* inner, std::int32_t* outer);

/// The same for a raw camera's pattern from its quadratics (rawPoint); AVX2 with FMA.
void countRawInsideAvx2(const std::uint8_t* img, int w, std::uint8_t bit, const float qu[6], const float qv[6],
                        const float* ox, const float* oy, const std::uint16_t* in_mask, const std::uint16_t* out_mask,
                        std::size_t n_padded, std::int32_t* inner, std::int32_t* outer);

/// projectQuadAvx2 on AArch64 NEON: two lanes of doubles, twice (the same operations in the same order).
void projectQuadNeon(const double R[9], const double t[3], const SphereQuad& s, const CameraGeometry& cam,
                     ProjectedQuad* out);
/// countInsideAvx2 on NEON: four points a step, each label byte loaded on its own (NEON has no gather); the
/// masks as one 32-bit lane per offset (all ones: that kind of point), so a step loads them as they are.
void countInsideNeon(const std::uint8_t* img, int w, std::uint8_t bit, float cx, float cy, float rx, float ry,
                     const float* ox, const float* oy, const std::uint32_t* in_lanes, const std::uint32_t* out_lanes,
                     std::size_t n_padded, std::int32_t* inner, std::int32_t* outer);
/// countRawInsideAvx2 on NEON (fused multiply-adds, as rawPoint's std::fma).
void countRawInsideNeon(const std::uint8_t* img, int w, std::uint8_t bit, const float qu[6], const float qv[6],
                        const float* ox, const float* oy, const std::uint32_t* in_lanes, const std::uint32_t* out_lanes,
                        std::size_t n_padded, std::int32_t* inner, std::int32_t* outer);

/// Both raw cameras' lenses and the stencil as 16 lanes (lane j: camera (j / 4) % 2), for rawQuadPairAvx512:
/// 4 spheres x 2 cameras x 6 stencil points fill kRawPasses passes of 16 lanes.
constexpr int kRawPasses = kRawStencilPoints / 2;
struct RawLanes
{
  alignas(64) float k1[16], k2[16], k3[16], k4[16], k5[16], k6[16], p1[16], p2[16];
  alignas(64) float fx[16], skew[16], fy[16], cu[16], cv[16];
  alignas(64) float sx[kRawPasses][16],
      sy[kRawPasses][16];          // per pass: the stencil offsets (lane j: point 2 pass + j / 8)
  alignas(32) float w2[8], h2[8];  // w - 2, h - 2: left in lanes 0-3, right in 4-7
  std::uint16_t fisheye = 0;       // lanes whose lens is equidistant
  bool rational = false;           // some lane's lens is rational_polynomial
  RawStencil stencil;
};
RawLanes rawLanes(const PointDistortion d[2], const RawStencil& stencil, const int w[2], const int h[2]);

/// A raw camera pair's four spheres (fu, fv, frx, fry: normalized centre and radii; visible set): the pattern
/// quadratics qu, qv from the stencil distorted 16 lanes at a time (rawSphereQuadratics), and kind kInside where
/// the quadratics' reach keeps every point in [1, w-2] x [1, h-2].
void rawQuadPairAvx512(const RawLanes& lanes, ProjectedQuad* left, ProjectedQuad* right);

/// Everything scoring a pose needs besides its projections.
struct PoseScoring
{
  const std::uint8_t* labels[2];
  int w[2], h[2];  // per camera
  const float *ox, *oy;
  const std::uint16_t *in_mask, *out_mask;
  std::size_t n_padded;
  const std::uint8_t* bits;  // colour bit per sphere
  std::size_t spheres, groups;
};
/// Inner and outer hits of one pose in both cameras (counts[cam][0] inner, [1] outer), AVX-512 throughout.
void scorePoseAvx512(const PoseScoring& g, const ProjectedQuad* pq, std::int32_t counts[2][2]);
/// The same for raw cameras: each point from its sphere's quadratics (rawPoint).
void scoreRawPoseAvx512(const PoseScoring& g, const ProjectedQuad* pq, std::int32_t counts[2][2]);

}  // namespace simd
#pragma GCC visibility pop
}  // namespace stereo_ga_pose
