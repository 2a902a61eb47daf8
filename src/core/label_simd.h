// The AVX2, AVX-512 and NEON classification kernels (internal). They repeat hsvFromRgb's float operations lane by lane
// (same operands, same order, IEEE division), so their label bytes equal the reference's for every colour; a test
// checks all 2^24 of them. Value gates become integer thresholds on max(r, g, b), found with the reference
// formula itself.
#pragma once

#include <cstdint>

namespace stereo_ga_pose
{
namespace label_simd
{
struct ColourGates
{
  int n = 0;  // colours
  float lo[8], hi[8];
  int wraps[8];  // window through 0/360
  int gate[8];   // the colour's saturation / value gate, an index into the distinct gates below
  int n_gates = 0;
  float min_s[8];
  int min_max[8];  // smallest max(r, g, b) whose V passes (256: none)
  /// The hue windows as ranges of IEEE bit patterns, for kernels that test a window with one integer subtraction
  /// and one unsigned compare (a defined hue is a float in [0, 360], whose bit patterns order as the floats do):
  /// colour k holds when (bits(h) - range_lo[k]) <= range_span[k], unsigned, flipped for the colours in
  /// `range_flip` (a window through 0 is tested as its complement, the open gap (hi, lo)). `ranges` is false
  /// when some window cannot be put so (a bound outside [0, 360], a window covering every hue).
  bool ranges = false;
  std::uint32_t range_lo[8], range_span[8];
  int range_flip = 0;
};

/// Fills `g`'s range fields from its lo, hi and wraps.
void setHueRanges(ColourGates* g);

// The kernels are internal to the core library (direct calls, no PLT); which one runs: cpuSimdLevel().
#pragma GCC visibility push(hidden)
/// Classifies the leading pixels of a row of `n` pixels of `step` bytes (3 or 4, red first when
/// `rgb_first`) into `dst`; returns how many it did (the rest, fewer than 12, is left to the caller).
int classifyRowAvx2(const std::uint8_t* px, int n, int step, bool rgb_first, const ColourGates& gates,
                    std::uint8_t* dst);
/// The same, 16 pixels at a time; does the whole row.
int classifyRowAvx512(const std::uint8_t* px, int n, int step, bool rgb_first, const ColourGates& gates,
                      std::uint8_t* dst);
/// The same on AArch64 with NEON (Advanced SIMD), 16 pixels a step (vld3q / vld4q); returns how many it did
/// (the rest, fewer than 16, is left to the caller). 0 elsewhere.
int classifyRowNeon(const std::uint8_t* px, int n, int step, bool rgb_first, const ColourGates& gates,
                    std::uint8_t* dst);
#pragma GCC visibility pop
}  // namespace label_simd
}  // namespace stereo_ga_pose
