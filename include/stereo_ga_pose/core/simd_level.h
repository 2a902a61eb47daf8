// Which SIMD kernels a fast path runs: chosen once at run time from what the CPU has (x86-64 AVX2,
// AVX-512), or forced lower for tests and comparisons. Every level gives the reference's results exactly.
#pragma once

namespace stereo_ga_pose
{
enum class SimdLevel
{
  kScalar,
  kAvx2,
  kAvx512,
  kBest  // the widest this CPU supports
};

/// The widest level this CPU supports (AVX-512 means F and BW).
SimdLevel cpuSimdLevel();
/// `wanted`, or the widest level below it that the CPU has; kBest becomes cpuSimdLevel().
SimdLevel usableSimdLevel(SimdLevel wanted);
const char* simdLevelName(SimdLevel level);

}  // namespace stereo_ga_pose
