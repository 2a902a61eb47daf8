// AVX2 kernels of the fast CPU backend: the projection of four spheres and the in-image point loops.
#include "cpu_fast_simd.h"
#include "cpu_fast_x86.h"

namespace stereo_ga_pose
{
namespace simd
{
#ifdef SGP_X86_SIMD
namespace
{
// ((a0 x + a1 y) + a2 z) + a3, the reference's left-to-right sum.
__attribute__((target("avx2"))) inline __m256d affineRow(const double* a, __m256d x, __m256d y, __m256d z)
{
  return _mm256_add_pd(
      _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(a[0]), x), _mm256_mul_pd(_mm256_set1_pd(a[1]), y)),
                    _mm256_mul_pd(_mm256_set1_pd(a[2]), z)),
      _mm256_set1_pd(a[3]));
}
}  // namespace

__attribute__((target("avx2"))) void projectQuadAvx2(const double R[9], const double t[3], const SphereQuad& s,
                                                     const CameraGeometry& cam, ProjectedQuad* out)
{
  const __m256d cx = _mm256_loadu_pd(s.x), cy = _mm256_loadu_pd(s.y), cz = _mm256_loadu_pd(s.z);
  // p = R c + t, summed left to right as projectTerm does.
  const double rt0[4] = {R[0], R[1], R[2], t[0]}, rt1[4] = {R[3], R[4], R[5], t[1]}, rt2[4] = {R[6], R[7], R[8], t[2]};
  const __m256d px = affineRow(rt0, cx, cy, cz), py = affineRow(rt1, cx, cy, cz), pz = affineRow(rt2, cx, cy, cz);
  // StereoRig::project: x = P0 px + P1 py + P2 pz + P3 (left to right), then x / w.
  const double* P = cam.P;
  const __m256d x = affineRow(P, px, py, pz), y = affineRow(P + 4, px, py, pz), w = affineRow(P + 8, px, py, pz);
  _mm256_store_pd(out->u, _mm256_div_pd(x, w));
  _mm256_store_pd(out->v, _mm256_div_pd(y, w));
  // StereoRig::projectSphere: d2 = dx dx + dy dy + dz dz, visible when depth > radius and d2 > r^2.
  const __m256d dx = _mm256_sub_pd(px, _mm256_set1_pd(cam.centre[0])),
                dy = _mm256_sub_pd(py, _mm256_set1_pd(cam.centre[1])),
                dz = _mm256_sub_pd(pz, _mm256_set1_pd(cam.centre[2]));
  const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
  const __m256d rad = _mm256_loadu_pd(s.radius);
  const __m256d r2 = _mm256_mul_pd(rad, rad);
  const int vis =
      _mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(w, rad, _CMP_GT_OQ), _mm256_cmp_pd(d2, r2, _CMP_GT_OQ)));
  const __m256d k = _mm256_div_pd(rad, _mm256_sqrt_pd(_mm256_sub_pd(d2, r2)));
  _mm256_store_pd(out->rx, _mm256_mul_pd(_mm256_set1_pd(cam.scale[0]), k));
  _mm256_store_pd(out->ry, _mm256_mul_pd(_mm256_set1_pd(cam.scale[1]), k));
  for (int l = 0; l < 4; ++l)
  {
    out->visible[l] = (vis >> l) & 1;
  }
}

// Each coordinate is (c + r * o) + 0.5 in float (pointCoordinate), then truncated: the floor, since the
// pattern is inside the image. The 4-byte gather at a label byte never reads past the image: the last point
// is at most at row h-2.
__attribute__((target("avx2"))) void countInsideAvx2(const std::uint8_t* img, int w, std::uint8_t bit, float cx,
                                                     float cy, float rx, float ry, const float* ox, const float* oy,
                                                     const std::uint16_t* in_mask, const std::uint16_t* out_mask,
                                                     std::size_t n_padded, std::int32_t* inner, std::int32_t* outer)
{
  const __m256 vcx = _mm256_set1_ps(cx), vcy = _mm256_set1_ps(cy), vrx = _mm256_set1_ps(rx), vry = _mm256_set1_ps(ry),
               half = _mm256_set1_ps(0.5f);
  const __m256i vw = _mm256_set1_epi32(w), vbit = _mm256_set1_epi32(bit);
  const int* base = reinterpret_cast<const int*>(img);
  int si = 0, so = 0;
  for (std::size_t k = 0; k < n_padded; k += 8)
  {
    const __m256i u =
        _mm256_cvttps_epi32(_mm256_add_ps(_mm256_add_ps(vcx, _mm256_mul_ps(vrx, _mm256_loadu_ps(ox + k))), half));
    const __m256i v =
        _mm256_cvttps_epi32(_mm256_add_ps(_mm256_add_ps(vcy, _mm256_mul_ps(vry, _mm256_loadu_ps(oy + k))), half));
    const __m256i px = _mm256_i32gather_epi32(base, _mm256_add_epi32(_mm256_mullo_epi32(v, vw), u), 1);
    const unsigned hit = static_cast<unsigned>(
        _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(px, vbit), vbit))));
    const unsigned shift = static_cast<unsigned>(k % 16);
    si += __builtin_popcount(hit & (in_mask[k / 16] >> shift) & 0xffu);
    so += __builtin_popcount(hit & (out_mask[k / 16] >> shift) & 0xffu);
  }
  *inner += si;
  *outer += so;
}

// countInsideAvx2 for a raw camera's pattern: each coordinate rawPoint's chain of fused multiply-adds.
__attribute__((target("avx2,fma"))) void countRawInsideAvx2(const std::uint8_t* img, int w, std::uint8_t bit,
                                                            const float qu[6], const float qv[6], const float* ox,
                                                            const float* oy, const std::uint16_t* in_mask,
                                                            const std::uint16_t* out_mask, std::size_t n_padded,
                                                            std::int32_t* inner, std::int32_t* outer)
{
  __m256 cu[6], cv[6];
  for (int k = 0; k < 6; ++k)
  {
    cu[k] = _mm256_set1_ps(qu[k]);
    cv[k] = _mm256_set1_ps(qv[k]);
  }
  const __m256i vw = _mm256_set1_epi32(w), vbit = _mm256_set1_epi32(bit);
  const int* base = reinterpret_cast<const int*>(img);
  int si = 0, so = 0;
  for (std::size_t k = 0; k < n_padded; k += 8)
  {
    const __m256 x = _mm256_loadu_ps(ox + k), y = _mm256_loadu_ps(oy + k);
    const __m256 uf =
        _mm256_fmadd_ps(y, _mm256_fmadd_ps(cu[5], y, cu[2]),
                        _mm256_fmadd_ps(x, _mm256_fmadd_ps(cu[4], y, _mm256_fmadd_ps(cu[3], x, cu[1])), cu[0]));
    const __m256 vf =
        _mm256_fmadd_ps(y, _mm256_fmadd_ps(cv[5], y, cv[2]),
                        _mm256_fmadd_ps(x, _mm256_fmadd_ps(cv[4], y, _mm256_fmadd_ps(cv[3], x, cv[1])), cv[0]));
    const __m256i idx = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_cvttps_epi32(vf), vw), _mm256_cvttps_epi32(uf));
    const __m256i px = _mm256_i32gather_epi32(base, idx, 1);
    const unsigned hit = static_cast<unsigned>(
        _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(px, vbit), vbit))));
    const unsigned shift = static_cast<unsigned>(k % 16);
    si += __builtin_popcount(hit & (in_mask[k / 16] >> shift) & 0xffu);
    so += __builtin_popcount(hit & (out_mask[k / 16] >> shift) & 0xffu);
  }
  *inner += si;
  *outer += so;
}
#else
void projectQuadAvx2(const double*, const double*, const SphereQuad&, const CameraGeometry&, ProjectedQuad*) {}
void countInsideAvx2(const std::uint8_t*, int, std::uint8_t, float, float, float, float, const float*, const float*,
                     const std::uint16_t*, const std::uint16_t*, std::size_t, std::int32_t*, std::int32_t*)
{
}
void countRawInsideAvx2(const std::uint8_t*, int, std::uint8_t, const float[6], const float[6], const float*,
                        const float*, const std::uint16_t*, const std::uint16_t*, std::size_t, std::int32_t*,
                        std::int32_t*)
{
}
#endif

}  // namespace simd
}  // namespace stereo_ga_pose
