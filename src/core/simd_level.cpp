#include "stereo_ga_pose/core/simd_level.h"

#include <algorithm>

#if defined(__aarch64__) && defined(__linux__)
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

namespace stereo_ga_pose
{
SimdLevel cpuSimdLevel()
{
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("popcnt"))
  {
    return SimdLevel::kAvx512;
  }
  if (__builtin_cpu_supports("avx2"))
  {
    return SimdLevel::kAvx2;
  }
#endif
#if defined(__aarch64__) && defined(__linux__)
  if (getauxval(AT_HWCAP) & HWCAP_ASIMD)
  {
    return SimdLevel::kNeon;
  }
#endif
  return SimdLevel::kScalar;
}

bool cpuHasFma()
{
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

SimdLevel usableSimdLevel(SimdLevel wanted)
{
  const SimdLevel best = cpuSimdLevel();
  if (wanted == SimdLevel::kBest)
  {
    return best;
  }
  const auto x86 = [](SimdLevel l) { return l == SimdLevel::kAvx2 || l == SimdLevel::kAvx512; };
  if (x86(wanted))
  {
    return x86(best) ? std::min(wanted, best) : SimdLevel::kScalar;
  }
  return wanted == SimdLevel::kNeon && best == SimdLevel::kNeon ? SimdLevel::kNeon : SimdLevel::kScalar;
}

const char* simdLevelName(SimdLevel level)
{
  switch (level)
  {
    case SimdLevel::kAvx512:
      return "avx512";
    case SimdLevel::kAvx2:
      return "avx2";
    case SimdLevel::kNeon:
      return "neon";
    case SimdLevel::kBest:
      return "best";
    default:
      return "scalar";
  }
}

}  // namespace stereo_ga_pose
