#include "label_simd.h"

#include <cmath>
#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's AVX-512 intrinsics start from undefined vectors, which -Wmaybe-uninitialized reports when they
// are inlined (a known false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#define SGP_X86_SIMD 1
#endif
#if defined(__aarch64__) && defined(__ARM_NEON)
#include <arm_neon.h>
#define SGP_NEON_SIMD 1
#endif

namespace stereo_ga_pose
{
namespace label_simd
{
void setHueRanges(ColourGates* g)
{
  const auto bits = [](float f)
  {
    std::uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
  };
  g->ranges = true;
  g->range_flip = 0;
  for (int k = 0; k < g->n; ++k)
  {
    float lo = g->lo[k], hi = g->hi[k];
    if (g->wraps[k])
    {
      // h >= lo or h <= hi, the complement of (hi, lo) = [next float above hi, next float below lo].
      const float a = std::nextafter(hi, 1e9f), b = std::nextafter(lo, -1e9f);
      lo = a;
      hi = b;
      g->range_flip |= 1 << k;
    }
    // A defined hue is never below +0, so a lower bound at or below 0 is +0.
    lo = lo <= 0.0f ? 0.0f : lo;
    if (!(lo <= hi) || !(hi >= 0.0f) || !(hi <= 360.0f) || !(lo <= 360.0f))
    {
      g->ranges = false;  // an empty range, or a bound these kernels do not order
      return;
    }
    g->range_lo[k] = bits(lo);
    g->range_span[k] = bits(hi) - bits(lo);
  }
}

#ifdef SGP_X86_SIMD
namespace
{
// Sixteen pixels per step, with masked loads and stores for the last ones (no byte outside the row is read
// or written), so it does whole rows. kColours / kGates > 0 fix the colour and gate counts at compile time
// (the default model's 4 and 1: the loops unroll, the gates stay in registers); 0 reads them from `gates`.
template <int kColours, int kGates, int kStep, bool kRgbFirst>
__attribute__((target("avx512f,avx512bw"))) int rowAvx512(const std::uint8_t* px, int n, const ColourGates& gates,
                                                          std::uint8_t* dst)
{
  constexpr int step = kStep;
  constexpr bool rgb_first = kRgbFirst;
  bool wraps[8];
  for (int k = 0; k < 8; ++k)
  {
    wraps[k] = k < gates.n && gates.wraps[k] != 0;
  }
  const __m512i spread = _mm512_setr_epi32(0, 1, 2, 0, 3, 4, 5, 0, 6, 7, 8, 0, 9, 10, 11, 0);
  // pshufb control, per 128-bit lane: bytes 0 1 2 - 3 4 5 - 6 7 8 - 9 10 11 - (- = zero)
  const int u0 = static_cast<int>(0x80020100u), u1 = static_cast<int>(0x80050403u), u2 = static_cast<int>(0x80080706u),
            u3 = static_cast<int>(0x800b0a09u);
  const __m512i unpack3 = _mm512_setr_epi32(u0, u1, u2, u3, u0, u1, u2, u3, u0, u1, u2, u3, u0, u1, u2, u3);
  const __m512i ff = _mm512_set1_epi32(0xff);
  const __m512 f60 = _mm512_set1_ps(60.0f), f360 = _mm512_set1_ps(360.0f), f2 = _mm512_set1_ps(2.0f),
               f4 = _mm512_set1_ps(4.0f), zero = _mm512_setzero_ps();
  const int nc = kColours > 0 ? kColours : gates.n;
  const int ng = kGates > 0 ? kGates : gates.n_gates;
  __m512 lo[8], hi[8], min_s[8];
  __m512i min_max[8], range_lo[8], range_span[8];
  // The fixed kernels (one shared gate) test windows as integer ranges of the hue's bit patterns (setHueRanges):
  // integer ops, which issue on more ports than float compares, and no case split for windows through 0.
  constexpr bool kRanges = kColours > 0 && kGates == 1;
  for (int k = 0; k < nc; ++k)
  {
    lo[k] = _mm512_set1_ps(gates.lo[k]);
    hi[k] = _mm512_set1_ps(gates.hi[k]);
    range_lo[k] = _mm512_set1_epi32(static_cast<int>(gates.range_lo[k]));
    range_span[k] = _mm512_set1_epi32(static_cast<int>(gates.range_span[k]));
  }
  const __m512i range_flip = _mm512_set1_epi32(gates.range_flip);
  for (int k = 0; k < ng; ++k)
  {
    min_s[k] = _mm512_set1_ps(gates.min_s[k]);
    min_max[k] = _mm512_set1_epi32(gates.min_max[k]);
  }
  for (int x = 0; x < n; x += 16)
  {
    const int count = n - x < 16 ? n - x : 16;
    const __mmask64 bytes = count * step == 64 ? ~0ull : (1ull << (count * step)) - 1;
    __m512i v = _mm512_maskz_loadu_epi8(bytes, px + x * step);
    if (step == 3)
    {
      v = _mm512_shuffle_epi8(_mm512_permutexvar_epi32(spread, v), unpack3);
    }
    const __m512i c0 = _mm512_and_si512(v, ff), c1 = _mm512_and_si512(_mm512_srli_epi32(v, 8), ff),
                  c2 = _mm512_and_si512(_mm512_srli_epi32(v, 16), ff);
    const __m512i r = rgb_first ? c0 : c2, g = c1, b = rgb_first ? c2 : c0;
    const __m512i mx = _mm512_max_epi32(r, _mm512_max_epi32(g, b));
    const __m512i d = _mm512_sub_epi32(mx, _mm512_min_epi32(r, _mm512_min_epi32(g, b)));
    const __mmask16 is_r = _mm512_cmpeq_epi32_mask(mx, r);
    const __mmask16 is_g = _mm512_kandn(is_r, _mm512_cmpeq_epi32_mask(mx, g));
    __m512i num = _mm512_sub_epi32(r, g);
    num = _mm512_mask_sub_epi32(num, is_g, b, r);
    num = _mm512_mask_sub_epi32(num, is_r, g, b);
    const __m512 fd = _mm512_cvtepi32_ps(d), fnum = _mm512_cvtepi32_ps(num);
    // Red: (60 num) / d. Green, blue: 60 (2 + num / d), 60 (4 + num / d). Then below 0 wraps by 360.
    const __m512 q = _mm512_div_ps(_mm512_mask_mul_ps(fnum, is_r, f60, fnum), fd);
    const __m512 base = _mm512_mask_blend_ps(is_g, f4, f2);
    __m512 h = _mm512_mask_blend_ps(is_r, _mm512_mul_ps(f60, _mm512_add_ps(base, q)), q);
    h = _mm512_mask_add_ps(h, _mm512_cmp_ps_mask(h, zero, _CMP_LT_OQ), h, f360);
    const __m512 s = _mm512_div_ps(fd, _mm512_cvtepi32_ps(mx));
    const __mmask16 defined = _mm512_cmpgt_epi32_mask(d, _mm512_setzero_si512());  // also means max > 0
    __mmask16 sv[8];
    for (int k = 0; k < ng; ++k)
    {
      sv[k] = _mm512_kand(_mm512_kand(_mm512_cmp_ps_mask(s, min_s[k], _CMP_GE_OQ), defined),
                          _mm512_cmpge_epi32_mask(mx, min_max[k]));
    }
    __m512i bits = _mm512_setzero_si512();
    for (int k = 0; k < nc && kRanges; ++k)
    {
      const __mmask16 in =
          _mm512_cmple_epu32_mask(_mm512_sub_epi32(_mm512_castps_si512(h), range_lo[k]), range_span[k]);
      bits = _mm512_mask_or_epi32(bits, in, bits, _mm512_set1_epi32(1 << k));
    }
    for (int k = 0; k < nc && !kRanges; ++k)
    {
      // A window not through 0: the second compare masked by the first (an AND for free); one shared gate is applied
      // once to all the bits below.
      const __mmask16 ge = _mm512_cmp_ps_mask(h, lo[k], _CMP_GE_OQ);
      const __mmask16 in_window = wraps[k] ? _mm512_kor(ge, _mm512_cmp_ps_mask(h, hi[k], _CMP_LE_OQ))
                                           : _mm512_mask_cmp_ps_mask(ge, h, hi[k], _CMP_LE_OQ);
      const __mmask16 in = kGates == 1 ? in_window : _mm512_kand(in_window, sv[gates.gate[k]]);
      bits = _mm512_mask_or_epi32(bits, in, bits, _mm512_set1_epi32(1 << k));
    }
    if (kRanges)
    {
      bits = _mm512_maskz_xor_epi32(sv[0], bits, range_flip);  // NaN hues (in no range) are not `defined`
    }
    else if (kGates == 1)
    {
      bits = _mm512_maskz_mov_epi32(sv[0], bits);
    }
    _mm512_mask_cvtepi32_storeu_epi8(dst + x, static_cast<__mmask16>(count == 16 ? 0xffff : (1u << count) - 1), bits);
  }
  return n;
}
}  // namespace

int classifyRowAvx512(const std::uint8_t* px, int n, int step, bool rgb_first, const ColourGates& gates,
                      std::uint8_t* dst)
{
  // The default model (4 colours, one shared S/V gate) and two such models on one classification (8 colours, one
  // gate) get loops the compiler unrolls; pixel order and size are template arguments so the loop carries no branch
  // on them.
  const int fixed = gates.n_gates == 1 && gates.ranges && (gates.n == 4 || gates.n == 8) ? gates.n : 0;
  using Row = int (*)(const std::uint8_t*, int, const ColourGates&, std::uint8_t*);
  static const Row rows[3][2][2] = {
      {{rowAvx512<0, 0, 3, false>, rowAvx512<0, 0, 3, true>}, {rowAvx512<0, 0, 4, false>, rowAvx512<0, 0, 4, true>}},
      {{rowAvx512<4, 1, 3, false>, rowAvx512<4, 1, 3, true>}, {rowAvx512<4, 1, 4, false>, rowAvx512<4, 1, 4, true>}},
      {{rowAvx512<8, 1, 3, false>, rowAvx512<8, 1, 3, true>}, {rowAvx512<8, 1, 4, false>, rowAvx512<8, 1, 4, true>}}};
  return rows[fixed / 4][step == 4 ? 1 : 0][rgb_first ? 1 : 0](px, n, gates, dst);
}

__attribute__((target("avx2"))) int classifyRowAvx2(const std::uint8_t* px, int n, int step, bool rgb_first,
                                                    const ColourGates& gates, std::uint8_t* dst)
{
  // A step loads 32 bytes: 8 pixels of 4 bytes, or 8 of 3 and 8 bytes more, which must stay inside the row.
  const int last = step == 4 ? n - 8 : n - 11;
  const __m256i spread = _mm256_setr_epi32(0, 1, 2, 3, 3, 4, 5, 6);  // 3-byte pixels 0-3 | 4-7 into the lanes
  const __m256i unpack3 = _mm256_setr_epi8(0, 1, 2, -1, 3, 4, 5, -1, 6, 7, 8, -1, 9, 10, 11, -1, 0, 1, 2, -1, 3, 4, 5,
                                           -1, 6, 7, 8, -1, 9, 10, 11, -1);
  const __m256i low_bytes = _mm256_setr_epi8(0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 0, 4, 8, 12,
                                             -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m256i ff = _mm256_set1_epi32(0xff);
  const __m256 f60 = _mm256_set1_ps(60.0f), f360 = _mm256_set1_ps(360.0f), f2 = _mm256_set1_ps(2.0f),
               f4 = _mm256_set1_ps(4.0f), zero = _mm256_setzero_ps();
  // The gates as vectors, once per row. A window is (h >= lo and h <= hi), or for one through 0
  // (h >= lo or h <= hi): written as and | (wraps & or), without a branch.
  __m256 lo[8], hi[8], min_s[8];
  __m256i wraps[8], min_max[8], bit[8], range_lo[8], range_span[8];
  const int nc = gates.n, ng = gates.n_gates;
  // One shared gate: the windows as integer ranges of the hue's bit patterns (setHueRanges), as for AVX-512.
  const bool ranges = ng == 1 && gates.ranges;
  for (int k = 0; k < nc; ++k)
  {
    lo[k] = _mm256_set1_ps(gates.lo[k]);
    hi[k] = _mm256_set1_ps(gates.hi[k]);
    wraps[k] = _mm256_set1_epi32(gates.wraps[k] ? -1 : 0);
    bit[k] = _mm256_set1_epi32(1 << k);
    range_lo[k] = _mm256_set1_epi32(static_cast<int>(gates.range_lo[k]));
    range_span[k] = _mm256_set1_epi32(static_cast<int>(gates.range_span[k]));
  }
  const __m256i range_flip = _mm256_set1_epi32(ranges ? gates.range_flip : 0);
  for (int k = 0; k < ng; ++k)
  {
    min_s[k] = _mm256_set1_ps(gates.min_s[k]);
    min_max[k] = _mm256_set1_epi32(gates.min_max[k] - 1);
  }
  int x = 0;
  for (; x <= last; x += 8)
  {
    __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(px + x * step));
    if (step == 3)
    {
      v = _mm256_shuffle_epi8(_mm256_permutevar8x32_epi32(v, spread), unpack3);
    }
    const __m256i c0 = _mm256_and_si256(v, ff), c1 = _mm256_and_si256(_mm256_srli_epi32(v, 8), ff),
                  c2 = _mm256_and_si256(_mm256_srli_epi32(v, 16), ff);
    const __m256i r = rgb_first ? c0 : c2, g = c1, b = rgb_first ? c2 : c0;
    const __m256i mx = _mm256_max_epi32(r, _mm256_max_epi32(g, b));
    const __m256i d = _mm256_sub_epi32(mx, _mm256_min_epi32(r, _mm256_min_epi32(g, b)));
    // Max channel as the reference picks it: red first, then green, else blue.
    const __m256i is_r = _mm256_cmpeq_epi32(mx, r);
    const __m256i is_g = _mm256_andnot_si256(is_r, _mm256_cmpeq_epi32(mx, g));
    const __m256i num = _mm256_blendv_epi8(_mm256_blendv_epi8(_mm256_sub_epi32(r, g), _mm256_sub_epi32(b, r), is_g),
                                           _mm256_sub_epi32(g, b), is_r);
    const __m256 fd = _mm256_cvtepi32_ps(d), fnum = _mm256_cvtepi32_ps(num);
    const __m256 red = _mm256_castsi256_ps(is_r);
    // Red: (60 num) / d. Green, blue: 60 (2 + num / d), 60 (4 + num / d). Then below 0 wraps by 360.
    const __m256 q = _mm256_div_ps(_mm256_blendv_ps(fnum, _mm256_mul_ps(f60, fnum), red), fd);
    const __m256 base = _mm256_blendv_ps(f4, f2, _mm256_castsi256_ps(is_g));
    __m256 h = _mm256_blendv_ps(_mm256_mul_ps(f60, _mm256_add_ps(base, q)), q, red);
    h = _mm256_blendv_ps(h, _mm256_add_ps(h, f360), _mm256_cmp_ps(h, zero, _CMP_LT_OQ));
    const __m256 s = _mm256_div_ps(fd, _mm256_cvtepi32_ps(mx));
    const __m256i defined = _mm256_cmpgt_epi32(d, _mm256_setzero_si256());  // also means max > 0
    __m256i sv[8];
    for (int k = 0; k < ng; ++k)
    {
      sv[k] = _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(s, min_s[k], _CMP_GE_OQ)),
                               _mm256_cmpgt_epi32(mx, min_max[k]));
    }
    __m256i bits = _mm256_setzero_si256();
    for (int k = 0; k < nc && ranges; ++k)
    {
      // Unsigned x <= span as min(x, span) == x (AVX2 has no unsigned compare).
      const __m256i off = _mm256_sub_epi32(_mm256_castps_si256(h), range_lo[k]);
      const __m256i in = _mm256_cmpeq_epi32(_mm256_min_epu32(off, range_span[k]), off);
      bits = _mm256_or_si256(bits, _mm256_and_si256(in, bit[k]));
    }
    bits = _mm256_xor_si256(bits, range_flip);
    for (int k = 0; k < nc && !ranges; ++k)
    {
      const __m256i ge = _mm256_castps_si256(_mm256_cmp_ps(h, lo[k], _CMP_GE_OQ));
      const __m256i le = _mm256_castps_si256(_mm256_cmp_ps(h, hi[k], _CMP_LE_OQ));
      const __m256i in_window =
          _mm256_or_si256(_mm256_and_si256(ge, le), _mm256_and_si256(wraps[k], _mm256_or_si256(ge, le)));
      const __m256i in = ng == 1 ? in_window : _mm256_and_si256(in_window, sv[gates.gate[k]]);
      bits = _mm256_or_si256(bits, _mm256_and_si256(in, bit[k]));
    }
    if (ng == 1)
    {
      bits = _mm256_and_si256(bits, sv[0]);  // one shared gate: once for all the colours
    }
    bits = _mm256_and_si256(bits, defined);
    const __m256i packed = _mm256_shuffle_epi8(bits, low_bytes);
    const std::uint32_t lo = static_cast<std::uint32_t>(_mm256_extract_epi32(packed, 0));
    const std::uint32_t hi = static_cast<std::uint32_t>(_mm256_extract_epi32(packed, 4));
    std::memcpy(dst + x, &lo, 4);
    std::memcpy(dst + x + 4, &hi, 4);
  }
  return x;
}
#else
int classifyRowAvx512(const std::uint8_t*, int, int, bool, const ColourGates&, std::uint8_t*) { return 0; }
int classifyRowAvx2(const std::uint8_t*, int, int, bool, const ColourGates&, std::uint8_t*) { return 0; }
#endif
#ifdef SGP_NEON_SIMD
namespace
{
// The gates as vectors, once per row. kColours / kGates > 0 fix the colour and gate counts at compile time (the
// default model's 4 and 1: the loops unroll and the gates stay in registers); 0 reads them from `gates`.
template <int kColours, int kGates>
struct NeonGates
{
  static constexpr int kC = kColours > 0 ? kColours : 8, kG = kGates > 0 ? kGates : 8;
  explicit NeonGates(const ColourGates& gates)
      : nc(kColours > 0 ? kColours : gates.n), ng(kGates > 0 ? kGates : gates.n_gates), gate(gates.gate)
  {
    for (int k = 0; k < nc; ++k)
    {
      lo[k] = vdupq_n_f32(gates.lo[k]);
      hi[k] = vdupq_n_f32(gates.hi[k]);
      wraps[k] = vdupq_n_u32(gates.wraps[k] ? ~0u : 0u);
      range_lo[k] = vdupq_n_u32(gates.range_lo[k]);
      range_span[k] = vdupq_n_u32(gates.range_span[k]);
    }
    ranges = ng == 1 && gates.ranges;  // one shared gate: the windows as integer ranges (setHueRanges)
    range_flip = vdupq_n_u32(ranges ? static_cast<std::uint32_t>(gates.range_flip) : 0u);
    for (int k = 0; k < ng; ++k)
    {
      min_s[k] = vdupq_n_f32(gates.min_s[k]);
      min_max[k] = vdupq_n_u32(static_cast<std::uint32_t>(gates.min_max[k]));
    }
  }
  // Four pixels' label bits from their max channel, max - min and hue numerator (the AVX2 kernel's
  // operations, lane by lane: same operands, same order, IEEE division).
  uint32x4_t bits(uint32x4_t mx, uint32x4_t d, int32x4_t num, uint32x4_t is_r, uint32x4_t is_g) const
  {
    const float32x4_t f60 = vdupq_n_f32(60.0f), f360 = vdupq_n_f32(360.0f), f2 = vdupq_n_f32(2.0f),
                      f4 = vdupq_n_f32(4.0f), zero = vdupq_n_f32(0.0f);
    const float32x4_t fd = vcvtq_f32_u32(d), fnum = vcvtq_f32_s32(num);
    // Red: (60 num) / d. Green, blue: 60 (2 + num / d), 60 (4 + num / d). Then below 0 wraps by 360.
    const float32x4_t q = vdivq_f32(vbslq_f32(is_r, vmulq_f32(f60, fnum), fnum), fd);
    const float32x4_t base = vbslq_f32(is_g, f2, f4);
    float32x4_t h = vbslq_f32(is_r, q, vmulq_f32(f60, vaddq_f32(base, q)));
    h = vbslq_f32(vcltq_f32(h, zero), vaddq_f32(h, f360), h);
    const float32x4_t s = vdivq_f32(fd, vcvtq_f32_u32(mx));
    const uint32x4_t defined = vcgtq_u32(d, vdupq_n_u32(0));  // also means max > 0
    uint32x4_t sv[kG];
    for (int k = 0; k < ng; ++k)
    {
      sv[k] = vandq_u32(vcgeq_f32(s, min_s[k]), vcgeq_u32(mx, min_max[k]));
    }
    uint32x4_t out = vdupq_n_u32(0);
    if (ranges)
    {
      for (int k = 0; k < nc; ++k)
      {
        const uint32x4_t in = vcleq_u32(vsubq_u32(vreinterpretq_u32_f32(h), range_lo[k]), range_span[k]);
        out = vorrq_u32(out, vandq_u32(in, vdupq_n_u32(1u << k)));
      }
      return vandq_u32(vandq_u32(veorq_u32(out, range_flip), sv[0]), defined);
    }
    for (int k = 0; k < nc; ++k)
    {
      const uint32x4_t ge = vcgeq_f32(h, lo[k]), le = vcleq_f32(h, hi[k]);
      const uint32x4_t in_window = vorrq_u32(vandq_u32(ge, le), vandq_u32(wraps[k], vorrq_u32(ge, le)));
      const uint32x4_t gate_ok = kGates == 1 ? sv[0] : sv[gate[k]];
      out = vorrq_u32(out, vandq_u32(vandq_u32(in_window, gate_ok), vdupq_n_u32(1u << k)));
    }
    return vandq_u32(out, defined);
  }
  float32x4_t lo[kC], hi[kC], min_s[kG];
  uint32x4_t wraps[kC], min_max[kG], range_lo[kC], range_span[kC], range_flip;
  int nc, ng;
  bool ranges;
  const int* gate;
};

// Widening helpers: lanes 0-3 / 4-7 of eight 16-bit values.
inline uint32x4_t lowU(uint16x8_t v) { return vmovl_u16(vget_low_u16(v)); }
inline uint32x4_t highU(uint16x8_t v) { return vmovl_u16(vget_high_u16(v)); }
inline int32x4_t lowS(int16x8_t v) { return vmovl_s16(vget_low_s16(v)); }
inline int32x4_t highS(int16x8_t v) { return vmovl_s16(vget_high_s16(v)); }

// Eight pixels (one half of a 16-pixel step) from their 8-bit channels and masks.
template <class Gates>
inline uint8x8_t eightPixels(const Gates& g, uint8x8_t r, uint8x8_t gr, uint8x8_t b, uint8x8_t mx, uint8x8_t d,
                             uint8x8_t is_r, uint8x8_t is_g)
{
  const int16x8_t r16 = vreinterpretq_s16_u16(vmovl_u8(r)), g16 = vreinterpretq_s16_u16(vmovl_u8(gr)),
                  b16 = vreinterpretq_s16_u16(vmovl_u8(b));
  const uint16x8_t mx16 = vmovl_u8(mx), d16 = vmovl_u8(d);
  const int16x8_t ir16 = vmovl_s8(vreinterpret_s8_u8(is_r)), ig16 = vmovl_s8(vreinterpret_s8_u8(is_g));
  const int16x8_t num16 = vbslq_s16(vreinterpretq_u16_s16(ir16), vsubq_s16(g16, b16),
                                    vbslq_s16(vreinterpretq_u16_s16(ig16), vsubq_s16(b16, r16), vsubq_s16(r16, g16)));
  const uint32x4_t lo_bits =
      g.bits(lowU(mx16), lowU(d16), lowS(num16), vreinterpretq_u32_s32(lowS(ir16)), vreinterpretq_u32_s32(lowS(ig16)));
  const uint32x4_t hi_bits = g.bits(highU(mx16), highU(d16), highS(num16), vreinterpretq_u32_s32(highS(ir16)),
                                    vreinterpretq_u32_s32(highS(ig16)));
  return vmovn_u16(vcombine_u16(vmovn_u32(lo_bits), vmovn_u32(hi_bits)));
}

template <int kColours, int kGates, int kStep, bool kRgbFirst>
int rowNeon(const std::uint8_t* px, int n, const ColourGates& gates, std::uint8_t* dst)
{
  const NeonGates<kColours, kGates> g(gates);
  int x = 0;
  for (; x + 16 <= n; x += 16)
  {
    uint8x16_t c0, c1, c2;
    if (kStep == 3)
    {
      const uint8x16x3_t v = vld3q_u8(px + x * 3);
      c0 = v.val[0];
      c1 = v.val[1];
      c2 = v.val[2];
    }
    else
    {
      const uint8x16x4_t v = vld4q_u8(px + x * 4);
      c0 = v.val[0];
      c1 = v.val[1];
      c2 = v.val[2];
    }
    const uint8x16_t r = kRgbFirst ? c0 : c2, gr = c1, b = kRgbFirst ? c2 : c0;
    const uint8x16_t mx = vmaxq_u8(r, vmaxq_u8(gr, b));
    const uint8x16_t d = vsubq_u8(mx, vminq_u8(r, vminq_u8(gr, b)));
    // Max channel as the reference picks it: red first, then green, else blue.
    const uint8x16_t is_r = vceqq_u8(mx, r);
    const uint8x16_t is_g = vbicq_u8(vceqq_u8(mx, gr), is_r);
    const uint8x8_t lo = eightPixels(g, vget_low_u8(r), vget_low_u8(gr), vget_low_u8(b), vget_low_u8(mx),
                                     vget_low_u8(d), vget_low_u8(is_r), vget_low_u8(is_g));
    const uint8x8_t hi = eightPixels(g, vget_high_u8(r), vget_high_u8(gr), vget_high_u8(b), vget_high_u8(mx),
                                     vget_high_u8(d), vget_high_u8(is_r), vget_high_u8(is_g));
    vst1q_u8(dst + x, vcombine_u8(lo, hi));
  }
  return x;
}
}  // namespace

int classifyRowNeon(const std::uint8_t* px, int n, int step, bool rgb_first, const ColourGates& gates,
                    std::uint8_t* dst)
{
  // As for AVX-512: the default model's 4 colours and one shared gate, and the pixel layout, as template
  // arguments.
  const bool common = gates.n == 4 && gates.n_gates == 1;
  if (step == 3)
  {
    if (rgb_first)
    {
      return common ? rowNeon<4, 1, 3, true>(px, n, gates, dst) : rowNeon<0, 0, 3, true>(px, n, gates, dst);
    }
    return common ? rowNeon<4, 1, 3, false>(px, n, gates, dst) : rowNeon<0, 0, 3, false>(px, n, gates, dst);
  }
  if (rgb_first)
  {
    return common ? rowNeon<4, 1, 4, true>(px, n, gates, dst) : rowNeon<0, 0, 4, true>(px, n, gates, dst);
  }
  return common ? rowNeon<4, 1, 4, false>(px, n, gates, dst) : rowNeon<0, 0, 4, false>(px, n, gates, dst);
}
#else
int classifyRowNeon(const std::uint8_t*, int, int, bool, const ColourGates&, std::uint8_t*) { return 0; }
#endif
}  // namespace label_simd
}  // namespace stereo_ga_pose
