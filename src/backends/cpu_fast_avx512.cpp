// AVX-512 kernels of the fast CPU backend: both cameras projected at once, raw lenses in 16 lanes, and a whole
// pose scored in one call.
#include "cpu_fast_simd.h"
#include "cpu_fast_x86.h"

namespace stereo_ga_pose
{
namespace simd
{
#ifdef SGP_X86_SIMD
namespace
{
__attribute__((target("avx512f"))) inline __m512d affineRow8(const double* a, std::size_t stride, __m512d x, __m512d y,
                                                             __m512d z)
{
  return _mm512_add_pd(
      _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_loadu_pd(a), x), _mm512_mul_pd(_mm512_loadu_pd(a + stride), y)),
                    _mm512_mul_pd(_mm512_loadu_pd(a + 2 * stride), z)),
      _mm512_loadu_pd(a + 3 * stride));
}
// ((r0 x + r1 y) + r2 z) + t, with R and t the same in every lane.
__attribute__((target("avx512f"))) inline __m512d rigidRow8(const double* r, double t, __m512d x, __m512d y, __m512d z)
{
  return _mm512_add_pd(
      _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_set1_pd(r[0]), x), _mm512_mul_pd(_mm512_set1_pd(r[1]), y)),
                    _mm512_mul_pd(_mm512_set1_pd(r[2]), z)),
      _mm512_set1_pd(t));
}
}  // namespace

__attribute__((target("avx512f"))) void projectQuadPairAvx512(const double R[9], const double t[3], const SphereQuad& s,
                                                              const double* cam_lanes, const double max_o[2],
                                                              ProjectedQuad* left, ProjectedQuad* right)
{
  // Lanes 0-3: the four spheres in the left camera, 4-7: the same spheres in the right camera.
  const __m512d cx = _mm512_broadcast_f64x4(_mm256_loadu_pd(s.x)), cy = _mm512_broadcast_f64x4(_mm256_loadu_pd(s.y)),
                cz = _mm512_broadcast_f64x4(_mm256_loadu_pd(s.z)),
                rad = _mm512_broadcast_f64x4(_mm256_loadu_pd(s.radius));
  const __m512d px = rigidRow8(R, t[0], cx, cy, cz), py = rigidRow8(R + 3, t[1], cx, cy, cz),
                pz = rigidRow8(R + 6, t[2], cx, cy, cz);
  const double* L = cam_lanes;  // CameraLanes: P[12] then centre[3], 8 lanes each
  const __m512d x = affineRow8(L + 0 * 8, 8, px, py, pz), y = affineRow8(L + 4 * 8, 8, px, py, pz),
                w = affineRow8(L + 8 * 8, 8, px, py, pz);
  const __m512d u = _mm512_div_pd(x, w), v = _mm512_div_pd(y, w);
  const __m512d dx = _mm512_sub_pd(px, _mm512_loadu_pd(L + 12 * 8)),
                dy = _mm512_sub_pd(py, _mm512_loadu_pd(L + 13 * 8)),
                dz = _mm512_sub_pd(pz, _mm512_loadu_pd(L + 14 * 8));
  const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
  const __m512d r2 = _mm512_mul_pd(rad, rad);
  const unsigned vis = _mm512_cmp_pd_mask(w, rad, _CMP_GT_OQ) & _mm512_cmp_pd_mask(d2, r2, _CMP_GT_OQ);
  const __m512d k = _mm512_div_pd(rad, _mm512_sqrt_pd(_mm512_sub_pd(d2, r2)));
  const __m512d rx = _mm512_mul_pd(_mm512_loadu_pd(L + 17 * 8), k), ry = _mm512_mul_pd(_mm512_loadu_pd(L + 18 * 8), k);
  ProjectedQuad* out[2] = {left, right};
  const __m512d res[4] = {u, v, rx, ry};
  double* dst[2][4] = {{left->u, left->v, left->rx, left->ry}, {right->u, right->v, right->rx, right->ry}};
  for (int q = 0; q < 4; ++q)
  {
    _mm256_store_pd(dst[0][q], _mm512_castpd512_pd256(res[q]));
    _mm256_store_pd(dst[1][q], _mm512_extractf64x4_pd(res[q], 1));
  }
  // The in-image test of CpuFastBackend::finish, lane by lane.
  const __m512d mx = _mm512_set1_pd(max_o[0]), my = _mm512_set1_pd(max_o[1]), one = _mm512_set1_pd(1.0);
  const unsigned inside =
      vis & _mm512_cmp_pd_mask(_mm512_sub_pd(u, _mm512_mul_pd(rx, mx)), one, _CMP_GE_OQ) &
      _mm512_cmp_pd_mask(_mm512_sub_pd(v, _mm512_mul_pd(ry, my)), one, _CMP_GE_OQ) &
      _mm512_cmp_pd_mask(_mm512_add_pd(u, _mm512_mul_pd(rx, mx)), _mm512_loadu_pd(L + 15 * 8), _CMP_LT_OQ) &
      _mm512_cmp_pd_mask(_mm512_add_pd(v, _mm512_mul_pd(ry, my)), _mm512_loadu_pd(L + 16 * 8), _CMP_LT_OQ);
  float* fdst[2][4] = {{left->fu, left->fv, left->frx, left->fry}, {right->fu, right->fv, right->frx, right->fry}};
  for (int q = 0; q < 4; ++q)
  {
    const __m256 f = _mm512_cvtpd_ps(res[q]);  // round to nearest, as static_cast<float>
    _mm_store_ps(fdst[0][q], _mm256_castps256_ps128(f));
    _mm_store_ps(fdst[1][q], _mm256_extractf128_ps(f, 1));
  }
  for (int l = 0; l < 8; ++l)
  {
    out[l / 4]->visible[l % 4] = (vis >> l) & 1u;
    out[l / 4]->kind[l % 4] = (inside >> l) & 1u ? kInside : ((vis >> l) & 1u ? kBorder : kHidden);
  }
}

namespace
{
// Which of 16 points (u, v: float coordinates with the 0.5 added) fall inside the image and on a label with
// the colour bit, tested as the scalar path tests them (u >= 0, v >= 0, u < w, v < h), only points inside
// gathered. A gather reads 4 bytes, so points among the image's last 3 bytes are read one by one.
struct CheckedImage
{
  __attribute__((target("avx512f"))) CheckedImage(const std::uint8_t* image, int w, int h, std::uint8_t colour_bit)
      : img(image),
        bit(colour_bit),
        wf(_mm512_set1_ps(static_cast<float>(w))),
        hf(_mm512_set1_ps(static_cast<float>(h))),
        vw(_mm512_set1_epi32(w)),
        vbit(_mm512_set1_epi32(colour_bit)),
        last_word(_mm512_set1_epi32(w * h - 4))
  {
  }
  __attribute__((target("avx512f"))) unsigned hits(__m512 uf, __m512 vf) const
  {
    const __m512 zero = _mm512_setzero_ps();
    const __mmask16 in_image = _mm512_cmp_ps_mask(uf, zero, _CMP_GE_OQ) & _mm512_cmp_ps_mask(vf, zero, _CMP_GE_OQ) &
                               _mm512_cmp_ps_mask(uf, wf, _CMP_LT_OQ) & _mm512_cmp_ps_mask(vf, hf, _CMP_LT_OQ);
    // Lanes outside the image may hold any value (a raw camera's lens sends far points anywhere): zero them
    // before the conversion so the index stays small.
    const __m512i idx = _mm512_add_epi32(_mm512_mullo_epi32(_mm512_cvttps_epi32(_mm512_maskz_mov_ps(in_image, vf)), vw),
                                         _mm512_cvttps_epi32(_mm512_maskz_mov_ps(in_image, uf)));
    const __mmask16 whole_word = _mm512_mask_cmple_epi32_mask(in_image, idx, last_word);
    const __m512i px = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), whole_word, idx, img, 1);
    unsigned hit = _mm512_mask_test_epi32_mask(whole_word, px, vbit);
    const unsigned tail = in_image & ~whole_word;
    if (tail)
    {
      alignas(64) int at[16];
      _mm512_store_si512(at, idx);
      for (unsigned l = 0; l < 16; ++l)
      {
        if ((tail >> l) & 1u)
        {
          hit |= ((img[at[l]] & bit) != 0 ? 1u : 0u) << l;
        }
      }
    }
    return hit;
  }
  const std::uint8_t* img;
  std::uint8_t bit;
  __m512 wf, hf;
  __m512i vw, vbit, last_word;
};
}  // namespace

namespace
{
__attribute__((target("avx512f"))) inline __m512 c(float f) { return _mm512_set1_ps(f); }
__attribute__((target("avx512f"))) inline __m512 lane(const float* a) { return _mm512_load_ps(a); }

// distortToPixel, 16 lanes with each lane's own lens (RawLanes): the same operations in the same order, selects
// where the scalar code branches; both models where the two cameras differ.
__attribute__((target("avx512f"))) inline void distort16(const RawLanes& d, __m512 x, __m512 y, __m512* u, __m512* v)
{
  const __m512 x2 = _mm512_mul_ps(x, x), y2 = _mm512_mul_ps(y, y);
  const __m512 r2 = _mm512_add_ps(x2, y2);
  __m512 xd = _mm512_setzero_ps(), yd = _mm512_setzero_ps();
  if (d.fisheye != 0)
  {
    const __m512 r = _mm512_sqrt_ps(r2);
    const __mmask16 big = _mm512_cmp_ps_mask(r, c(1.0f), _CMP_GT_OQ);
    const __m512 a = _mm512_mask_blend_ps(big, r, _mm512_div_ps(c(1.0f), r));
    const __mmask16 mid = _mm512_cmp_ps_mask(a, c(0.41421356f), _CMP_GT_OQ);
    const __m512 z = _mm512_mask_blend_ps(mid, a, _mm512_div_ps(_mm512_sub_ps(a, c(1.0f)), _mm512_add_ps(a, c(1.0f))));
    const __m512 z2 = _mm512_mul_ps(z, z);
    __m512 q = c(1.0f / 13.0f);
    q = _mm512_sub_ps(_mm512_mul_ps(q, z2), c(1.0f / 11.0f));
    q = _mm512_add_ps(_mm512_mul_ps(q, z2), c(1.0f / 9.0f));
    q = _mm512_sub_ps(_mm512_mul_ps(q, z2), c(1.0f / 7.0f));
    q = _mm512_add_ps(_mm512_mul_ps(q, z2), c(1.0f / 5.0f));
    q = _mm512_sub_ps(_mm512_mul_ps(q, z2), c(1.0f / 3.0f));
    __m512 t = _mm512_add_ps(z, _mm512_mul_ps(_mm512_mul_ps(z, z2), q));
    t = _mm512_mask_blend_ps(mid, t, _mm512_add_ps(t, c(0.78539816f)));
    const __m512 th = _mm512_mask_blend_ps(big, t, _mm512_sub_ps(c(1.57079633f), t));
    const __m512 t2 = _mm512_mul_ps(th, th);
    const __m512 p = _mm512_fmadd_ps(
        _mm512_fmadd_ps(_mm512_fmadd_ps(_mm512_fmadd_ps(lane(d.k4), t2, lane(d.k3)), t2, lane(d.k2)), t2, lane(d.k1)),
        t2, c(1.0f));
    const __mmask16 far = _mm512_cmp_ps_mask(r, c(1e-12f), _CMP_GT_OQ);
    const __m512 s = _mm512_mask_blend_ps(far, c(1.0f), _mm512_div_ps(_mm512_mul_ps(th, p), r));
    xd = _mm512_mul_ps(x, s);
    yd = _mm512_mul_ps(y, s);
  }
  if (d.fisheye != 0xffff)
  {
    __m512 radial =
        _mm512_fmadd_ps(_mm512_fmadd_ps(_mm512_fmadd_ps(lane(d.k3), r2, lane(d.k2)), r2, lane(d.k1)), r2, c(1.0f));
    if (d.rational)
    {
      radial = _mm512_div_ps(
          radial,
          _mm512_fmadd_ps(_mm512_fmadd_ps(_mm512_fmadd_ps(lane(d.k6), r2, lane(d.k5)), r2, lane(d.k4)), r2, c(1.0f)));
    }
    const __m512 xy2 = _mm512_mul_ps(c(2.0f), _mm512_mul_ps(x, y));
    const __m512 px = _mm512_fmadd_ps(
        x, radial, _mm512_fmadd_ps(lane(d.p1), xy2, _mm512_mul_ps(lane(d.p2), _mm512_fmadd_ps(c(2.0f), x2, r2))));
    const __m512 py = _mm512_fmadd_ps(
        y, radial, _mm512_fmadd_ps(lane(d.p2), xy2, _mm512_mul_ps(lane(d.p1), _mm512_fmadd_ps(c(2.0f), y2, r2))));
    xd = _mm512_mask_blend_ps(d.fisheye, px, xd);
    yd = _mm512_mask_blend_ps(d.fisheye, py, yd);
  }
  *u = _mm512_fmadd_ps(lane(d.fx), xd, _mm512_fmadd_ps(lane(d.skew), yd, lane(d.cu)));
  *v = _mm512_fmadd_ps(lane(d.fy), yd, lane(d.cv));
}

__attribute__((target("avx512f"))) inline __m256 lowHalf(__m512 a) { return _mm512_castps512_ps256(a); }
__attribute__((target("avx512f"))) inline __m256 highHalf(__m512 a)
{
  return _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(a), 1));
}

// rawQuadratic for 8 lanes (4 spheres, left then right) from the 3 passes (pass p: stencil point 2p in the low
// half, 2p + 1 in the high half); the coefficients go to left->q / right->q; returns rawReach.
__attribute__((target("avx512f"), always_inline)) inline __m256 rawQuadratic8(const __m512 f[3], const RawStencil& st,
                                                                              float left[6][4], float right[6][4])
{
  const __m256 f0 = lowHalf(f[0]), f1 = highHalf(f[0]), f2 = lowHalf(f[1]), f3 = highHalf(f[1]), f4 = lowHalf(f[2]),
               f5 = highHalf(f[2]);
  const __m256 sx = _mm256_add_ps(f1, f2), sy = _mm256_add_ps(f3, f4), c2 = _mm256_mul_ps(_mm256_set1_ps(2.0f), f0);
  const __m256 q[6] = {
      f0,
      _mm256_mul_ps(_mm256_sub_ps(f1, f2), _mm256_set1_ps(st.ix)),
      _mm256_mul_ps(_mm256_sub_ps(f3, f4), _mm256_set1_ps(st.iy)),
      _mm256_mul_ps(_mm256_sub_ps(sx, c2), _mm256_set1_ps(st.ixx)),
      _mm256_mul_ps(_mm256_add_ps(_mm256_sub_ps(_mm256_sub_ps(f5, f1), f3), f0), _mm256_set1_ps(st.ixy)),
      _mm256_mul_ps(_mm256_sub_ps(sy, c2), _mm256_set1_ps(st.iyy))};
  const float e[6] = {0.0f, st.mx, st.my, st.mx * st.mx, st.mx * st.my, st.my * st.my};
  const __m256 sign = _mm256_set1_ps(-0.0f);
  __m256 reach = _mm256_setzero_ps();
  for (int k = 0; k < 6; ++k)
  {
    _mm_store_ps(left[k], _mm256_castps256_ps128(q[k]));
    _mm_store_ps(right[k], _mm256_extractf128_ps(q[k], 1));
    const __m256 t = _mm256_mul_ps(_mm256_andnot_ps(sign, q[k]), _mm256_set1_ps(e[k]));
    reach = k == 1 ? t : (k > 1 ? _mm256_add_ps(reach, t) : reach);
  }
  return reach;
}

// [a, b, a, b] from two quads of four floats.
__attribute__((target("avx512f"))) inline __m512 pairLanes(const float* a, const float* b)
{
  const __m128 la = _mm_load_ps(a), lb = _mm_load_ps(b);
  return _mm512_insertf32x4(_mm512_insertf32x4(_mm512_insertf32x4(_mm512_castps128_ps512(la), lb, 1), la, 2), lb, 3);
}
}  // namespace

RawLanes rawLanes(const PointDistortion d[2], const RawStencil& st, const int w[2], const int h[2])
{
  RawLanes r;
  r.rational = d[0].rational || d[1].rational;
  for (int j = 0; j < 16; ++j)
  {
    const int cam = (j / 4) % 2;
    const PointDistortion& p = d[cam];
    r.k1[j] = p.k1;
    r.k2[j] = p.k2;
    r.k3[j] = p.k3;
    r.k4[j] = p.k4;
    // A polynomial lens's rational terms are zero (den = 1 exactly), so every lane may divide.
    r.k5[j] = p.model == 1 ? 0.0f : p.k5;
    r.k6[j] = p.model == 1 ? 0.0f : p.k6;
    r.p1[j] = p.p1;
    r.p2[j] = p.p2;
    r.fx[j] = p.fx;
    r.skew[j] = p.skew;
    r.fy[j] = p.fy;
    r.cu[j] = p.cu;
    r.cv[j] = p.cv;
    r.fisheye |= static_cast<std::uint16_t>(p.model == 1 ? 1u << j : 0u);
    for (int pass = 0; pass < kRawPasses; ++pass)
    {
      const int k = 2 * pass + j / 8;
      r.sx[pass][j] = kRawStencilX[k] * st.mx;
      r.sy[pass][j] = kRawStencilY[k] * st.my;
    }
  }
  for (int l = 0; l < 8; ++l)
  {
    r.w2[l] = static_cast<float>(w[l / 4] - 2);
    r.h2[l] = static_cast<float>(h[l / 4] - 2);
  }
  r.stencil = st;
  return r;
}

__attribute__((target("avx512f"))) void rawQuadPairAvx512(const RawLanes& d, ProjectedQuad* left, ProjectedQuad* right)
{
  // Lane j: camera (j / 4) % 2, sphere j % 4, stencil point 2 pass + j / 8 (rawCoordinate's c + r * o).
  const __m512 cu = pairLanes(left->fu, right->fu), cv = pairLanes(left->fv, right->fv),
               rx = pairLanes(left->frx, right->frx), ry = pairLanes(left->fry, right->fry);
  __m512 fu[kRawPasses], fv[kRawPasses];
  for (int p = 0; p < kRawPasses; ++p)
  {
    distort16(d, _mm512_add_ps(cu, _mm512_mul_ps(rx, lane(d.sx[p]))),
              _mm512_add_ps(cv, _mm512_mul_ps(ry, lane(d.sy[p]))), &fu[p], &fv[p]);
  }
  const __m256 reach_u = rawQuadratic8(fu, d.stencil, left->qu, right->qu),
               reach_v = rawQuadratic8(fv, d.stencil, left->qv, right->qv);
  const __m256 u0 = lowHalf(fu[0]), v0 = lowHalf(fv[0]), one = _mm256_set1_ps(1.0f);
  const int inside = _mm256_movemask_ps(
      _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(_mm256_sub_ps(u0, reach_u), one, _CMP_GE_OQ),
                                  _mm256_cmp_ps(_mm256_sub_ps(v0, reach_v), one, _CMP_GE_OQ)),
                    _mm256_and_ps(_mm256_cmp_ps(_mm256_add_ps(u0, reach_u), _mm256_load_ps(d.w2), _CMP_LT_OQ),
                                  _mm256_cmp_ps(_mm256_add_ps(v0, reach_v), _mm256_load_ps(d.h2), _CMP_LT_OQ))));
  ProjectedQuad* out[2] = {left, right};
  for (int l = 0; l < 8; ++l)
  {
    ProjectedQuad* q = out[l / 4];
    q->kind[l % 4] = !q->visible[l % 4] ? kHidden : ((inside >> l) & 1 ? kInside : kBorder);
  }
}

namespace
{
// Where one sphere's evaluation points land, 16 offsets at a time, with the half pixel (so truncation of a
// point inside the image is its nearest pixel): a rectified disc, (c + r * o) + 0.5 as pointCoordinate ...
struct DiscPoints
{
  __attribute__((target("avx512f"))) DiscPoints(const ProjectedQuad& q, std::size_t l)
      : cx(_mm512_set1_ps(q.fu[l])),
        cy(_mm512_set1_ps(q.fv[l])),
        rx(_mm512_set1_ps(q.frx[l])),
        ry(_mm512_set1_ps(q.fry[l])),
        half(_mm512_set1_ps(0.5f))
  {
  }
  __attribute__((target("avx512f"))) void at(__m512 ox, __m512 oy, __m512* u, __m512* v) const
  {
    *u = _mm512_add_ps(_mm512_add_ps(cx, _mm512_mul_ps(rx, ox)), half);
    *v = _mm512_add_ps(_mm512_add_ps(cy, _mm512_mul_ps(ry, oy)), half);
  }
  __m512 cx, cy, rx, ry, half;
};

// ... or a raw camera's pattern through its quadratics, rawPoint's chain of fused multiply-adds.
struct RawPoints
{
  __attribute__((target("avx512f"))) RawPoints(const ProjectedQuad& q, std::size_t l)
  {
    for (int k = 0; k < 6; ++k)
    {
      cu[k] = _mm512_set1_ps(q.qu[k][l]);
      cv[k] = _mm512_set1_ps(q.qv[k][l]);
    }
  }
  __attribute__((target("avx512f"))) static __m512 point(const __m512 c[6], __m512 ox, __m512 oy)
  {
    return _mm512_fmadd_ps(oy, _mm512_fmadd_ps(c[5], oy, c[2]),
                           _mm512_fmadd_ps(ox, _mm512_fmadd_ps(c[4], oy, _mm512_fmadd_ps(c[3], ox, c[1])), c[0]));
  }
  __attribute__((target("avx512f"))) void at(__m512 ox, __m512 oy, __m512* u, __m512* v) const
  {
    *u = point(cu, ox, oy);
    *v = point(cv, ox, oy);
  }
  __m512 cu[6], cv[6];
};

// All spheres of a pose in both cameras, their points placed by Points: the in-image ones unchecked with the
// offsets held in registers (kChunks steps of 16 fixed at compile time; 0: any length, offsets from memory),
// border ones through CheckedImage.
template <int kChunks, typename Points>
__attribute__((target("avx512f,popcnt"))) void scorePoseT(const PoseScoring& g, const ProjectedQuad* pq,
                                                          std::int32_t counts[2][2])
{
  constexpr int kHeld = kChunks > 0 ? kChunks : 1;
  const int chunks = kChunks > 0 ? kChunks : static_cast<int>(g.n_padded / 16);
  __m512 ox[kHeld], oy[kHeld];
  for (int c = 0; c < kHeld && kChunks > 0; ++c)
  {
    ox[c] = _mm512_loadu_ps(g.ox + 16 * c);
    oy[c] = _mm512_loadu_ps(g.oy + 16 * c);
  }
  for (int cam = 0; cam < 2; ++cam)
  {
    const __m512i vw = _mm512_set1_epi32(g.w[cam]);
    int si = 0, so = 0;
    const std::uint8_t* img = g.labels[cam];
    for (std::size_t s = 0; s < g.spheres; ++s)
    {
      const ProjectedQuad& q = pq[cam * g.groups + s / 4];
      const std::size_t l = s % 4;
      if (q.kind[l] == kHidden)
      {
        continue;
      }
      const Points points(q, l);
      if (q.kind[l] == kBorder)
      {
        const CheckedImage image(img, g.w[cam], g.h[cam], g.bits[s]);
        for (int c = 0; c < chunks; ++c)
        {
          __m512 uf, vf;
          points.at(_mm512_loadu_ps(g.ox + 16 * c), _mm512_loadu_ps(g.oy + 16 * c), &uf, &vf);
          const unsigned hit = image.hits(uf, vf);
          si += __builtin_popcount(hit & g.in_mask[c]);
          so += __builtin_popcount(hit & g.out_mask[c]);
        }
        continue;
      }
      const __m512i vbit = _mm512_set1_epi32(g.bits[s]);
      for (int c = 0; c < chunks; ++c)
      {
        __m512 uf, vf;
        points.at(kChunks > 0 ? ox[c % kHeld] : _mm512_loadu_ps(g.ox + 16 * c),
                  kChunks > 0 ? oy[c % kHeld] : _mm512_loadu_ps(g.oy + 16 * c), &uf, &vf);
        const __m512i u = _mm512_cvttps_epi32(uf), v = _mm512_cvttps_epi32(vf);
        const __m512i px = _mm512_i32gather_epi32(_mm512_add_epi32(_mm512_mullo_epi32(v, vw), u), img, 1);
        const unsigned hit = _mm512_test_epi32_mask(px, vbit);
        si += __builtin_popcount(hit & g.in_mask[c]);
        so += __builtin_popcount(hit & g.out_mask[c]);
      }
    }
    counts[cam][0] = si;
    counts[cam][1] = so;
  }
}

template <typename Points>
void scorePose(const PoseScoring& g, const ProjectedQuad* pq, std::int32_t counts[2][2])
{
  switch (g.n_padded / 16)
  {
    case 1:
      scorePoseT<1, Points>(g, pq, counts);
      return;
    case 2:
      scorePoseT<2, Points>(g, pq, counts);
      return;
    case 3:
      scorePoseT<3, Points>(g, pq, counts);  // the paper's 24 + 24 points
      return;
    case 4:
      scorePoseT<4, Points>(g, pq, counts);
      return;
    default:
      scorePoseT<0, Points>(g, pq, counts);  // longer patterns: offsets from memory
  }
}
}  // namespace

void scorePoseAvx512(const PoseScoring& g, const ProjectedQuad* pq, std::int32_t counts[2][2])
{
  scorePose<DiscPoints>(g, pq, counts);
}

void scoreRawPoseAvx512(const PoseScoring& g, const ProjectedQuad* pq, std::int32_t counts[2][2])
{
  scorePose<RawPoints>(g, pq, counts);
}
#else
void scorePoseAvx512(const PoseScoring&, const ProjectedQuad*, std::int32_t[2][2]) {}
void projectQuadPairAvx512(const double*, const double*, const SphereQuad&, const double*, const double*,
                           ProjectedQuad*, ProjectedQuad*)
{
}
RawLanes rawLanes(const PointDistortion[2], const RawStencil& st, const int[2], const int[2])
{
  RawLanes r;
  r.stencil = st;
  return r;
}
void rawQuadPairAvx512(const RawLanes&, ProjectedQuad*, ProjectedQuad*) {}
void scoreRawPoseAvx512(const PoseScoring&, const ProjectedQuad*, std::int32_t[2][2]) {}
#endif

}  // namespace simd
}  // namespace stereo_ga_pose
