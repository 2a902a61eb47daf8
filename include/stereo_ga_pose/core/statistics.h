// The one median/percentile helper of the package (bench, accuracy, replay summary, node diagnostics), and the
// NEES bound both accuracy and the replay summary judge a covariance by.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace stereo_ga_pose
{
/// The q-quantile (q in [0, 1]) of `v` by linear interpolation between order statistics; 0 for no values.
inline double percentile(std::vector<double> v, double q)
{
  if (v.empty())
  {
    return 0.0;
  }
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

inline double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

/// The chi-square 95 % bound for 3 degrees of freedom: a consistent covariance puts 5 % of NEES values above it.
constexpr double kNees95Bound3 = 7.8147;

/// The normalized estimation error squared e^T S^-1 e of a 3-vector error against its covariance; infinite when
/// S is not positive definite (a covariance that cannot be inverted explains no error).
inline double nees3(const Eigen::Vector3d& e, const Eigen::Matrix3d& S)
{
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(S);
  return ldlt.info() == Eigen::Success && ldlt.isPositive() ? e.dot(ldlt.solve(e))
                                                            : std::numeric_limits<double>::infinity();
}

}  // namespace stereo_ga_pose
