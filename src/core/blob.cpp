#include "blob.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace stereo_ga_pose
{
namespace detail
{
Blob measureBlob(const cv::Mat& bits, std::uint8_t bit, const Eigen::Vector2d& uv, double wx, double wy)
{
  Blob b;
  // Clamped in double before any conversion: a window far outside the image (or not finite) must not
  // overflow the int cast.
  if (!uv.allFinite() || !std::isfinite(wx) || !std::isfinite(wy) || !(wx > 0.0) || !(wy > 0.0))
  {
    return b;
  }
  const auto clampTo = [](double x, int hi) { return static_cast<int>(std::min(std::max(x, -1.0), hi + 1.0)); };
  const int u0 = std::max(0, clampTo(std::floor(uv.x() - wx), bits.cols));
  const int u1 = std::min(bits.cols - 1, clampTo(std::ceil(uv.x() + wx), bits.cols));
  const int v0 = std::max(0, clampTo(std::floor(uv.y() - wy), bits.rows));
  const int v1 = std::min(bits.rows - 1, clampTo(std::ceil(uv.y() + wy), bits.rows));
  if (u1 < u0 || v1 < v0)
  {
    return b;
  }
  // The window's membership once (bit set and inside the ellipse), with a border of non-members, so that each pixel's
  // four neighbours are read rather than tested again. Each row's span inside the ellipse is solved for once, and
  // only it is read: the loops below do no per-pixel geometry, and integer sums (exact) replace double ones.
  const int gw = u1 - u0 + 3, gh = v1 - v0 + 3;
  std::vector<std::uint8_t> grid(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh), 0);
  std::vector<std::pair<int, int>> span(static_cast<std::size_t>(v1 - v0 + 1), {1, 0});  // [first, last] u per row
  for (int v = v0; v <= v1; ++v)
  {
    const double dv = (v - uv.y()) / wy;
    const double left = 1.0 - dv * dv;
    if (left < 0.0)
    {
      continue;
    }
    // u inside when ((u - uv.x) / wx)^2 <= left: the same test as per pixel, widened by one and re-checked at the
    // ends, so that rounding cannot move a pixel across the boundary.
    const double half = wx * std::sqrt(left);
    int a = std::max(u0, static_cast<int>(std::floor(uv.x() - half)) - 1);
    int z = std::min(u1, static_cast<int>(std::ceil(uv.x() + half)) + 1);
    const auto in = [&](int u)
    {
      const double du = (u - uv.x()) / wx;
      return du * du + dv * dv <= 1.0;
    };
    while (a <= z && !in(a))
    {
      ++a;
    }
    while (z >= a && !in(z))
    {
      --z;
    }
    if (a > z)
    {
      continue;
    }
    span[static_cast<std::size_t>(v - v0)] = {a, z};
    const std::uint8_t* row = bits.ptr<std::uint8_t>(v) + a;
    std::uint8_t* g = &grid[static_cast<std::size_t>(v - v0 + 1) * gw + 1 + static_cast<std::size_t>(a - u0)];
    for (int j = 0; j <= z - a; ++j)
    {
      g[j] = (row[j] & bit) ? 1 : 0;
    }
  }
  // About the ellipse's perimeter (a ring of pixels), and never more than the window holds: wx, wy are the
  // prediction's, unbounded for a pose near the camera, while the window is clamped to the image.
  b.rim.reserve(std::min(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh),
                         static_cast<std::size_t>(std::min(8.0 * (wx + wy), 1e6))));
  // Per row: the count and the sum of u, and which members have a neighbour outside, in loops without branches
  // (the compiler vectorizes them); only the rim's few pixels are then visited one by one.
  std::vector<std::uint8_t> rim_flag(static_cast<std::size_t>(gw), 0);
  std::int64_t su = 0, sv = 0;
  for (int v = v0; v <= v1; ++v)
  {
    const auto [a, z] = span[static_cast<std::size_t>(v - v0)];
    if (a > z)
    {
      continue;
    }
    // Row v's span from u = a on (j = u - a), with the rows above and below: the grid's border keeps every
    // neighbour read inside it.
    const std::uint8_t* g = &grid[static_cast<std::size_t>(v - v0 + 1) * gw + 1 + static_cast<std::size_t>(a - u0)];
    const std::uint8_t* up = g - gw;
    const std::uint8_t* down = g + gw;
    std::uint8_t* __restrict flag = rim_flag.data();
    const int n = z - a + 1;
    int count = 0, row_sj = 0;
    for (int j = 0; j < n; ++j)
    {
      count += g[j];
      row_sj += g[j] * j;
    }
    for (int j = 0; j < n; ++j)
    {
      flag[j] = g[j] & ~(g[j - 1] & g[j + 1] & up[j] & down[j]);
    }
    for (int j = 0; j < n; ++j)
    {
      if (flag[j])
      {
        b.rim.emplace_back(Eigen::Vector2d(a + j, v), Eigen::Vector2d((g[j - 1] ? 0 : -1) + (g[j + 1] ? 0 : 1),
                                                                      (up[j] ? 0 : -1) + (down[j] ? 0 : 1)));
      }
    }
    su += row_sj + static_cast<std::int64_t>(count) * a;
    sv += static_cast<std::int64_t>(count) * v;
    b.n += count;
  }
  if (b.n > 0)
  {
    b.centroid = Eigen::Vector2d(static_cast<double>(su) / b.n, static_cast<double>(sv) / b.n);
    for (const auto& rp : b.rim)
    {
      b.rim_moment += (rp.first - b.centroid).cwiseAbs2();
    }
  }
  return b;
}

namespace
{
constexpr double kArcEdgePx = 1.2;
constexpr double kArcRadiusPx = 0.3;
constexpr int kArcMinPixels = 12;
}  // namespace

bool fitVisibleArc(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& rim, const Eigen::Vector2d& start,
                   double ax, double ay, Eigen::Vector2d* centre, Eigen::Vector2d* sigma)
{
  const double fx = std::max(ax - 0.5, 1.0), fy = std::max(ay - 0.5, 1.0), r = 0.5 * (fx + fy);
  Eigen::Vector2d c = start;
  Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
  Eigen::Vector2d mean_dir = Eigen::Vector2d::Zero();
  double sum_e2 = 0.0;
  int n = 0;
  for (int it = 0; it < 8; ++it)
  {
    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    N.setZero();
    mean_dir.setZero();
    sum_e2 = 0.0;
    n = 0;
    for (const auto& [p, outwards] : rim)
    {
      // In the circle's scaled frame: distance from the centre in units of the radius, residual in pixels.
      const Eigen::Vector2d d((p.x() - c.x()) / fx, (p.y() - c.y()) / fy);
      const double rho = d.norm();
      const double e = (rho - 1.0) * r;
      if (!(rho > 0.0) || e < -1.5 || e > 2.0)
      {
        continue;
      }
      const Eigen::Vector2d dir = d / rho;
      if (outwards.dot(dir) < 0.3 * outwards.norm())
      {
        continue;
      }
      const Eigen::Vector2d J(-dir.x() * r / fx, -dir.y() * r / fy);  // d e / d c
      H += J * J.transpose();
      g += J * e;
      N += dir * dir.transpose();
      mean_dir += dir;
      sum_e2 += e * e;
      ++n;
    }
    if (n < kArcMinPixels || std::abs(H.determinant()) < 1e-9)
    {
      return false;
    }
    const Eigen::Vector2d step = -H.ldlt().solve(g);
    if (!step.allFinite())
    {
      return false;
    }
    c += step;
    if (step.norm() < 1e-4)
    {
      break;
    }
  }
  if ((c - start).norm() > 0.5 * r)
  {
    return false;  // not the ball the window was put on
  }
  const double s2 = std::max(kArcEdgePx * kArcEdgePx, sum_e2 / std::max(1, n - 2));
  const Eigen::Matrix2d cov = s2 * N.inverse();
  mean_dir /= n;
  const Eigen::Vector2d radius_part = kArcRadiusPx * mean_dir.cwiseAbs();
  *centre = c;
  *sigma = (cov.diagonal() + radius_part.cwiseAbs2()).cwiseSqrt();
  return sigma->allFinite();
}

double visibleArea(const Eigen::Vector2d& uv, double ax, double ay, int cols, int rows)
{
  if (!uv.allFinite() || !(ax > 0.0) || !(ay > 0.0))
  {
    return 0.0;
  }
  const int v0 = std::max(0, static_cast<int>(std::ceil(std::max(uv.y() - ay, -1.0))));
  const int v1 = std::min(rows - 1, static_cast<int>(std::floor(std::min(uv.y() + ay, rows + 1.0))));
  double n = 0.0;
  for (int v = v0; v <= v1; ++v)
  {
    const double dv = (v - uv.y()) / ay;
    const double half = ax * std::sqrt(std::max(0.0, 1.0 - dv * dv));
    const double lo = std::max(0.0, std::ceil(uv.x() - half)), hi = std::min(cols - 1.0, std::floor(uv.x() + half));
    n += std::max(0.0, hi - lo + 1.0);
  }
  return n;
}

}  // namespace detail
}  // namespace stereo_ga_pose
