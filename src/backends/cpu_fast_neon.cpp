// AArch64 NEON kernels of the fast CPU backend: the AVX2 kernels' operations, two double or four float lanes a step.
#include "cpu_fast_simd.h"

#if defined(__aarch64__) && defined(__ARM_NEON)
#include <arm_neon.h>
#define SGP_NEON_SIMD 1
#endif

namespace stereo_ga_pose
{
namespace simd
{
#ifdef SGP_NEON_SIMD
namespace
{
// ((a0 x + a1 y) + a2 z) + a3 on two lanes, the reference's left-to-right sum (no fused multiply-add: the
// library is built with -ffp-contract=off).
inline float64x2_t affineRow2(const double* a, float64x2_t x, float64x2_t y, float64x2_t z)
{
  return vaddq_f64(vaddq_f64(vaddq_f64(vmulq_f64(vdupq_n_f64(a[0]), x), vmulq_f64(vdupq_n_f64(a[1]), y)),
                             vmulq_f64(vdupq_n_f64(a[2]), z)),
                   vdupq_n_f64(a[3]));
}

// Four hits as lanes: all ones where the label byte has the colour bit.
inline uint32x4_t hits4(const std::uint8_t* img, int32x4_t idx, uint32x4_t vbit)
{
  uint32x4_t px = vdupq_n_u32(0);
  px = vsetq_lane_u32(img[vgetq_lane_s32(idx, 0)], px, 0);
  px = vsetq_lane_u32(img[vgetq_lane_s32(idx, 1)], px, 1);
  px = vsetq_lane_u32(img[vgetq_lane_s32(idx, 2)], px, 2);
  px = vsetq_lane_u32(img[vgetq_lane_s32(idx, 3)], px, 3);
  return vtstq_u32(px, vbit);
}

// rawPoint: fma(oy, fma(q5, oy, q2), fma(ox, fma(q4, oy, fma(q3, ox, q1)), q0)); vfmaq_f32(a, b, c) = b c + a.
inline float32x4_t rawPoint4(const float32x4_t q[6], float32x4_t x, float32x4_t y)
{
  return vfmaq_f32(vfmaq_f32(q[0], x, vfmaq_f32(vfmaq_f32(q[1], q[3], x), q[4], y)), y, vfmaq_f32(q[2], q[5], y));
}
}  // namespace

void projectQuadNeon(const double R[9], const double t[3], const SphereQuad& s, const CameraGeometry& cam,
                     ProjectedQuad* out)
{
  const double rt0[4] = {R[0], R[1], R[2], t[0]}, rt1[4] = {R[3], R[4], R[5], t[1]}, rt2[4] = {R[6], R[7], R[8], t[2]};
  const double* P = cam.P;
  for (int h = 0; h < 4; h += 2)
  {
    const float64x2_t cx = vld1q_f64(s.x + h), cy = vld1q_f64(s.y + h), cz = vld1q_f64(s.z + h);
    // p = R c + t, then StereoRig::project: x = P0 px + P1 py + P2 pz + P3 (left to right), then x / w.
    const float64x2_t px = affineRow2(rt0, cx, cy, cz), py = affineRow2(rt1, cx, cy, cz),
                      pz = affineRow2(rt2, cx, cy, cz);
    const float64x2_t x = affineRow2(P, px, py, pz), y = affineRow2(P + 4, px, py, pz),
                      w = affineRow2(P + 8, px, py, pz);
    vst1q_f64(out->u + h, vdivq_f64(x, w));
    vst1q_f64(out->v + h, vdivq_f64(y, w));
    // StereoRig::projectSphere: d2 = dx dx + dy dy + dz dz, visible when depth > radius and d2 > r^2.
    const float64x2_t dx = vsubq_f64(px, vdupq_n_f64(cam.centre[0])), dy = vsubq_f64(py, vdupq_n_f64(cam.centre[1])),
                      dz = vsubq_f64(pz, vdupq_n_f64(cam.centre[2]));
    const float64x2_t d2 = vaddq_f64(vaddq_f64(vmulq_f64(dx, dx), vmulq_f64(dy, dy)), vmulq_f64(dz, dz));
    const float64x2_t rad = vld1q_f64(s.radius + h);
    const float64x2_t r2 = vmulq_f64(rad, rad);
    const uint64x2_t vis = vandq_u64(vcgtq_f64(w, rad), vcgtq_f64(d2, r2));
    const float64x2_t k = vdivq_f64(rad, vsqrtq_f64(vsubq_f64(d2, r2)));
    vst1q_f64(out->rx + h, vmulq_f64(vdupq_n_f64(cam.scale[0]), k));
    vst1q_f64(out->ry + h, vmulq_f64(vdupq_n_f64(cam.scale[1]), k));
    out->visible[h] = vgetq_lane_u64(vis, 0) != 0;
    out->visible[h + 1] = vgetq_lane_u64(vis, 1) != 0;
  }
}

// Each coordinate is (c + r * o) + 0.5 in float (pointCoordinate), then truncated: the floor, since the
// pattern is inside the image.
void countInsideNeon(const std::uint8_t* img, int w, std::uint8_t bit, float cx, float cy, float rx, float ry,
                     const float* ox, const float* oy, const std::uint32_t* in_lanes, const std::uint32_t* out_lanes,
                     std::size_t n_padded, std::int32_t* inner, std::int32_t* outer)
{
  const float32x4_t vcx = vdupq_n_f32(cx), vcy = vdupq_n_f32(cy), vrx = vdupq_n_f32(rx), vry = vdupq_n_f32(ry),
                    half = vdupq_n_f32(0.5f);
  const int32x4_t vw = vdupq_n_s32(w);
  const uint32x4_t vbit = vdupq_n_u32(bit);
  uint32x4_t si = vdupq_n_u32(0), so = vdupq_n_u32(0);  // minus the counts: a true lane is all ones
  for (std::size_t k = 0; k < n_padded; k += 4)
  {
    const int32x4_t u = vcvtq_s32_f32(vaddq_f32(vaddq_f32(vcx, vmulq_f32(vrx, vld1q_f32(ox + k))), half));
    const int32x4_t v = vcvtq_s32_f32(vaddq_f32(vaddq_f32(vcy, vmulq_f32(vry, vld1q_f32(oy + k))), half));
    const uint32x4_t hit = hits4(img, vmlaq_s32(u, v, vw), vbit);
    si = vsubq_u32(si, vandq_u32(hit, vld1q_u32(in_lanes + k)));
    so = vsubq_u32(so, vandq_u32(hit, vld1q_u32(out_lanes + k)));
  }
  *inner += static_cast<std::int32_t>(vaddvq_u32(si));
  *outer += static_cast<std::int32_t>(vaddvq_u32(so));
}

void countRawInsideNeon(const std::uint8_t* img, int w, std::uint8_t bit, const float qu[6], const float qv[6],
                        const float* ox, const float* oy, const std::uint32_t* in_lanes, const std::uint32_t* out_lanes,
                        std::size_t n_padded, std::int32_t* inner, std::int32_t* outer)
{
  float32x4_t cu[6], cv[6];
  for (int k = 0; k < 6; ++k)
  {
    cu[k] = vdupq_n_f32(qu[k]);
    cv[k] = vdupq_n_f32(qv[k]);
  }
  const int32x4_t vw = vdupq_n_s32(w);
  const uint32x4_t vbit = vdupq_n_u32(bit);
  uint32x4_t si = vdupq_n_u32(0), so = vdupq_n_u32(0);
  for (std::size_t k = 0; k < n_padded; k += 4)
  {
    const float32x4_t x = vld1q_f32(ox + k), y = vld1q_f32(oy + k);
    const int32x4_t u = vcvtq_s32_f32(rawPoint4(cu, x, y)), v = vcvtq_s32_f32(rawPoint4(cv, x, y));
    const uint32x4_t hit = hits4(img, vmlaq_s32(u, v, vw), vbit);
    si = vsubq_u32(si, vandq_u32(hit, vld1q_u32(in_lanes + k)));
    so = vsubq_u32(so, vandq_u32(hit, vld1q_u32(out_lanes + k)));
  }
  *inner += static_cast<std::int32_t>(vaddvq_u32(si));
  *outer += static_cast<std::int32_t>(vaddvq_u32(so));
}
#else
void projectQuadNeon(const double*, const double*, const SphereQuad&, const CameraGeometry&, ProjectedQuad*) {}
void countInsideNeon(const std::uint8_t*, int, std::uint8_t, float, float, float, float, const float*, const float*,
                     const std::uint32_t*, const std::uint32_t*, std::size_t, std::int32_t*, std::int32_t*)
{
}
void countRawInsideNeon(const std::uint8_t*, int, std::uint8_t, const float[6], const float[6], const float*,
                        const float*, const std::uint32_t*, const std::uint32_t*, std::size_t, std::int32_t*,
                        std::int32_t*)
{
}
#endif

}  // namespace simd
}  // namespace stereo_ga_pose
