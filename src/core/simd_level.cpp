#include "stereo_ga_pose/core/simd_level.h"

#include <algorithm>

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
  return SimdLevel::kScalar;
}

SimdLevel usableSimdLevel(SimdLevel wanted)
{
  const SimdLevel best = cpuSimdLevel();
  return wanted == SimdLevel::kBest ? best : std::min(wanted, best);
}

const char* simdLevelName(SimdLevel level)
{
  switch (level)
  {
    case SimdLevel::kAvx512:
      return "avx512";
    case SimdLevel::kAvx2:
      return "avx2";
    case SimdLevel::kBest:
      return "best";
    default:
      return "scalar";
  }
}

}  // namespace stereo_ga_pose
