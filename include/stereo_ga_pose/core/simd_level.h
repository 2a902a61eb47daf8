// Which SIMD kernels a fast path runs: chosen once at run time from what the CPU has (x86-64 AVX2, AVX-512;
// AArch64 NEON, i.e. Advanced SIMD), or forced lower for tests and comparisons. Every level gives the
// reference's results exactly.
#pragma once

namespace stereo_ga_pose
{
enum class SimdLevel
{
  kScalar,
  kAvx2,
  kAvx512,
  kNeon,  // AArch64 Advanced SIMD (the ZCU104's Cortex-A53)
  kBest   // the widest this CPU supports
};

/// The widest level this CPU supports (AVX-512 means F and BW; NEON: the ASIMD hardware capability).
SimdLevel cpuSimdLevel();
/// `wanted`, or the widest level below it that the CPU has; kBest becomes cpuSimdLevel(). A level of another
/// architecture (AVX2 on an arm64 CPU, NEON on x86-64) becomes kScalar.
SimdLevel usableSimdLevel(SimdLevel wanted);
/// x86-64 FMA (what the AVX2 raw-lens loop needs beside AVX2); false elsewhere. Like cpuSimdLevel(), the one
/// place the CPU is asked.
bool cpuHasFma();
const char* simdLevelName(SimdLevel level);

}  // namespace stereo_ga_pose
