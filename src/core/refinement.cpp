#include "stereo_ga_pose/core/refinement.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace stereo_ga_pose
{
namespace
{
// The centroid noise of a binary blob comes from its rim: each rim pixel's label is a coin flip between
// "ball" and "background" (anti-aliasing, sensor noise, JPEG, blur), and a flip at (u, v) moves the centroid by
// ((u, v) - centroid) / n. So the centroid's variance along u is kRimFlipVariance * sum over rim pixels of
// (u - centroid)^2 / n^2, with n the pixel count. The factor was measured on renders (shading, noise, blur,
// glossy highlights, JPEG): `accuracy --conditions` prints the ratio of measured to predicted error (its
// "centre px (/ sigma)" column).
constexpr double kRimFlipVariance = 0.25;
// A blob whose pixel count strays from the predicted ellipse's area is partly hidden (or merged with a
// neighbour): its centroid moves by about the missing share times the radius (a cap of the disc, centred about
// 0.8 radii out, over the 1 - share that remain). Counts within kAreaSlack of the ellipse are the rim's own
// jitter (renders: 0.98-1.005 for whole balls), already in the rim term.
constexpr double kAreaSlack = 0.03;
constexpr double kAreaShift = 1.0;

struct Blob
{
  int n = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Vector2d rim_moment = Eigen::Vector2d::Zero();  // sum over rim pixels of (u - cu)^2, (v - cv)^2
  /// The rim pixels themselves, each with the sum of the directions to its neighbours outside the blob (which
  /// side the background is on: outwards on the ball's outline, inwards along an occluder's edge).
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> rim;
};

// The pixels carrying `bit` inside the ellipse (u, v, wx, wy): their count, centroid and rim moments. A rim
// pixel is a blob pixel with a 4-neighbour outside the blob.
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

// A ball partly hidden (a pole, a box's edge) keeps part of its outline, and that arc says where its centre
// is, where the blob's centroid (pulled away from the hidden part) does not. The ball's image is taken as the
// circle of the predicted ellipse's area, semi-axes (ax, ay) along u and v; rim pixels sit about half a pixel
// inside the true edge. Gauss-Newton on the centre over the rim pixels within [-1.5, +2] px of that circle
// whose background side faces outwards (an occluder's edge lies inside, with the background on its inner side). The
// centre's covariance is the fit's: s^2 (sum n n^T)^-1 with n the radial directions and s the residual spread (at least
// kArcEdgePx), plus a radius error of kArcRadiusPx along the arc's mean direction (a half arc moves its centre with the
// radius, a whole one does not).
constexpr double kArcEdgePx = 1.2;
constexpr double kArcRadiusPx = 0.3;
constexpr int kArcMinPixels = 12;
// Only blobs clearly short of their ellipse: blur and JPEG shrink whole blobs by up to ~10 %, and a circle fitted
// to a smeared outline is worse than its centroid.
constexpr double kArcBelowRatio = 0.85;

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

// Sub-pixel edges. A pixel on a ball's outline mixes the ball's colour with the background's in proportion to
// what it covers (anti-aliasing, and blur, which is linear in colour too). So along a ray across the outline,
// each sample's share of the ball's colour, (c - c_out) . (c_ball - c_out) / |c_ball - c_out|^2, falls from 1
// to 0, and the outline is where it is one half, wherever the classifier's thresholds cut that ramp (a bright
// rim further out than a dark one, a smeared rim further out still, a cast moving both). For each rim pixel
// whose background side faces outwards, the profile along the ray from the blob's centre, kEdgeReach px either
// side, gives that crossing; a circle through the crossings (in coordinates where the predicted ellipse is a
// circle, radius tied to the prediction by kEdgeRadiusPrior) gives the centre. Its covariance is the fit's: the
// crossings' residual spread s^2 (J^T J)^-1, times the profiles' measured 25-75 % width in pixels (neighbouring
// crossings share that much of the image, so they are not independent), times kEdgeCorrelation (measured on
// renders: `accuracy --conditions`' "centre px (/ sigma)" column, 0.8-1.2 across clean, casts, blur, dim light
// and noise, glossy balls through JPEG).
constexpr double kEdgeReach = 4.0;
constexpr double kEdgeMinContrast = 24.0;  // 8-bit colour distance between the ball's side and the background's
constexpr double kEdgeRadiusPrior = 0.02;  // the outline's radius against the prediction, relative
constexpr double kEdgeCorrelation = 2.5;
// A partly hidden outline: its arc's crossings are fewer and nearer the occluder, whose own edge and shadow bend
// the profiles (renders with a pole: errors about 2.4 times the whole outline's model).
constexpr double kEdgePartialFactor = 6.0;
constexpr double kEdgeOutlierPx = 1.5;
// The fit's sigma is conservative (kEdgeCorrelation: where a frame mixes edge-located balls with blob-located
// ones, tighter edge sigmas outweighed the blobs, and a tracked white-balance ramp lost its track); the share of
// its square that the errors measured on renders fill, for a whole outline and for a partly hidden one.
constexpr double kEdgeVarianceRatio = 0.25;
constexpr double kEdgePartialVarianceRatio = 1.0;
// The profile's passes: the colour deep inside, then just inside the ramp, then the rim's own, unmixed.
constexpr int kEdgePasses = 3;
// The same ball's edge errors in the two images are alike (the same shading, blur and cast, seen from nearly the
// same side), so they cancel in its disparity: their correlation, set on renders (README, "Sub-pixel edges").
constexpr double kEdgeCameraCorrelation = 0.8;
constexpr double kEdgeNearPx = 2.5;  // rim pixels this far off the predicted outline are not on it
constexpr int kEdgeMinPoints = 12;
constexpr std::size_t kEdgeMaxPoints = 48;

// The colour (first three channels) over a window of the image, read bilinearly as floats straight from its
// 8-bit pixels (the profiles touch a thin ring of the window, a few hundred reads per outline: converting or
// caching pixels first costs more than it saves).
class ColourPatch
{
 public:
  ColourPatch(const cv::Mat& image, const Eigen::Vector2d& uv, double wx, double wy) : image_(image)
  {
    u0_ = std::max(0, static_cast<int>(std::floor(uv.x() - wx)));
    v0_ = std::max(0, static_cast<int>(std::floor(uv.y() - wy)));
    const int u1 = std::min(image.cols - 1, static_cast<int>(std::ceil(uv.x() + wx)));
    const int v1 = std::min(image.rows - 1, static_cast<int>(std::ceil(uv.y() + wy)));
    if (u1 - u0_ >= 2 && v1 - v0_ >= 2)
    {
      cols_ = u1 - u0_ + 1;
      rows_ = v1 - v0_ + 1;
    }
  }
  bool empty() const { return cols_ == 0; }
  bool inside(double u, double v) const
  {
    return u >= u0_ && v >= v0_ && u <= u0_ + cols_ - 1.0 && v <= v0_ + rows_ - 1.0;
  }
  Eigen::Vector3f at(double u, double v) const
  {
    const double x = u - u0_, y = v - v0_;
    const int x0 = std::min(static_cast<int>(x), cols_ - 2), y0 = std::min(static_cast<int>(y), rows_ - 2);
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    const int ch = image_.channels();
    const std::uint8_t* p00 = image_.ptr<std::uint8_t>(v0_ + y0) + static_cast<std::ptrdiff_t>(u0_ + x0) * ch;
    const std::uint8_t* p10 = p00 + image_.step[0];
    const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    Eigen::Vector3f c;
    for (int k = 0; k < 3; ++k)
    {
      c[k] = w00 * p00[k] + w01 * p00[ch + k] + w10 * p10[k] + w11 * p10[ch + k];
    }
    return c;
  }

 private:
  const cv::Mat& image_;
  int u0_ = 0, v0_ = 0, cols_ = 0, rows_ = 0;
};

// The crossing of `level` on the profile, first from the inside, by linear interpolation; false if none.
bool crossing(const double* prof, int n, double level, double* t)
{
  for (int i = 0; i + 1 < n; ++i)
  {
    if (prof[i] >= level && prof[i + 1] < level)
    {
      *t = i + (prof[i] - level) / (prof[i] - prof[i + 1]);
      return true;
    }
  }
  return false;
}

bool fitEdges(const cv::Mat& image, const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& rim,
              const Eigen::Vector2d& c0, double ax, double ay, bool whole, Eigen::Vector2d* centre,
              Eigen::Vector2d* sigma, double* width_px)
{
  if (rim.size() < static_cast<std::size_t>(kEdgeMinPoints) || !(ax > 1.0) || !(ay > 1.0))
  {
    return false;
  }
  const double reach = std::min(kEdgeReach, 0.6 * std::min(ax, ay));
  ColourPatch patch(image, c0, ax + reach + 2.0, ay + reach + 2.0);
  if (patch.empty())
  {
    return false;
  }
  constexpr int kSteps = 2 * static_cast<int>(kEdgeReach) + 1;
  const int steps = 2 * static_cast<int>(std::floor(reach)) + 1;
  const double half = 0.5 * (steps - 1);
  std::vector<Eigen::Vector2d> pts;  // crossings, in the normalized frame (predicted ellipse: unit circle at c0)
  pts.reserve(kEdgeMaxPoints);
  double width_sum = 0.0;
  // The rim pixels on the predicted outline whose background side faces outwards (not an occluder's edge, whose
  // background is on the inner side), at most kEdgeMaxPoints of them spread evenly by angle: neighbouring rim
  // pixels' profiles overlap, so more of them add cost and little information. (The rim is in raster order, so
  // every k-th of it would take one side of the ball.) One pixel per angular bin (a pseudo-angle, no
  // trigonometry), the one nearest the bin's start.
  std::array<Eigen::Vector2d, kEdgeMaxPoints> bin_pixel;
  std::array<double, kEdgeMaxPoints> bin_offset;
  bin_offset.fill(2.0);
  for (const auto& rp : rim)
  {
    const Eigen::Vector2d r = rp.first - c0;
    if (r.norm() >= 1.0 && rp.second.squaredNorm() > 0.0 && rp.second.normalized().dot(r.normalized()) >= 0.5 &&
        std::abs(Eigen::Vector2d(r.x() / ax, r.y() / ay).norm() - 1.0) * std::min(ax, ay) <= kEdgeNearPx)
    {
      const double p = r.y() / (std::abs(r.x()) + std::abs(r.y()));                      // [-1, 1]
      const double angle = (r.x() >= 0.0 ? 1.0 + p : 3.0 - p) * (kEdgeMaxPoints / 4.0);  // [0, kEdgeMaxPoints)
      const std::size_t k = std::min(kEdgeMaxPoints - 1, static_cast<std::size_t>(std::max(0.0, angle)));
      const double offset = angle - static_cast<double>(k);
      if (offset < bin_offset[k])
      {
        bin_offset[k] = offset;
        bin_pixel[k] = rp.first;
      }
    }
  }
  for (std::size_t k = 0; k < kEdgeMaxPoints; ++k)
  {
    if (bin_offset[k] > 1.0)
    {
      continue;  // no rim pixel in this bin
    }
    const Eigen::Vector2d& pixel = bin_pixel[k];
    const Eigen::Vector2d r = pixel - c0;
    const Eigen::Vector2d d = r.normalized();
    const Eigen::Vector2d a = pixel - half * d, b = pixel + half * d;
    if (!patch.inside(a.x(), a.y()) || !patch.inside(b.x(), b.y()))
    {
      continue;
    }
    Eigen::Vector3f colour[kSteps];
    for (int i = 0; i < steps; ++i)
    {
      const Eigen::Vector2d q = a + i * d;
      colour[i] = patch.at(q.x(), q.y());
    }
    // Each sample as the share of the ball's colour in a mix with the background's (linear: anti-aliasing and
    // blur mix colours linearly, whatever the hue, the cast or the background's own tint). Which colour of the
    // ball: the one at its rim, which shading makes darker or brighter than any colour inside (a Lambertian
    // sphere's brightness changes fastest at its limb, and how, depends on the light and on the ball's direction
    // from the camera). A first pass with the colour deep inside finds the ramp; the second reads the colour just
    // inside it; the third unmixes the ramp's own samples (kEdgePasses).
    const Eigen::Vector3f outside = colour[steps - 1];
    Eigen::Vector3f ball = colour[0];
    double t50 = 0.0, t25 = 0.0, t75 = 0.0;
    bool found = false;
    for (int pass = 0; pass < kEdgePasses; ++pass)
    {
      const Eigen::Vector3f span = ball - outside;
      if (span.norm() < kEdgeMinContrast)
      {
        found = false;
        break;
      }
      double share[kSteps];
      const float inv = 1.0f / span.squaredNorm();
      for (int i = 0; i < steps; ++i)
      {
        share[i] = (colour[i] - outside).dot(span) * inv;
      }
      found =
          crossing(share, steps, 0.5, &t50) && crossing(share, steps, 0.75, &t75) && crossing(share, steps, 0.25, &t25);
      if (!found || pass + 1 == kEdgePasses)
      {
        break;
      }
      if (pass == 0)
      {
        const double inner = std::max(0.0, t50 - std::max(1.0, 2.0 * std::abs(t25 - t75)));
        const int i0 = std::min(steps - 2, static_cast<int>(inner));
        ball = colour[i0] + static_cast<float>(inner - i0) * (colour[i0 + 1] - colour[i0]);
        continue;
      }
      // The rim's own colour. Shading scales the ball's colour and keeps its direction u, so each ramp sample is
      // c - c_out = a k u - a c_out: coverage a, the rim's brightness k. Off u only the background's part is left,
      // so a is read there, and k from a and the part along u, by least squares over the ramp (shares 0.1-0.9).
      // On renders this took the outlines' shading bias out: the centres' error at the true pose 0.077 -> 0.052 px
      // clean, the bias in depth +0.12 -> +0.03 mm, far balls 1.53 -> 0.84 mm (README, "Sub-pixel edges").
      const Eigen::Vector3f u = ball.normalized();
      const Eigen::Vector3f perp = outside - u * u.dot(outside);
      if (perp.norm() < kEdgeMinContrast)
      {
        break;  // the background's colour is (nearly) the ball's: no second coordinate to read a from
      }
      const float inv_perp = 1.0f / perp.squaredNorm();
      const float u_out = u.dot(outside);
      double sak = 0.0, saa = 0.0;
      for (int i = 0; i < steps; ++i)
      {
        if (share[i] > 0.1 && share[i] < 0.9)
        {
          const double cover = perp.dot(outside - colour[i]) * inv_perp;
          const double ak = u.dot(colour[i] - outside) + cover * u_out;
          sak += ak * cover;
          saa += cover * cover;
        }
      }
      if (!(saa > 0.0))
      {
        break;
      }
      ball = static_cast<float>(sak / saa) * u;
    }
    if (!found)
    {
      continue;
    }
    const Eigen::Vector2d e = a + t50 * d - c0;
    pts.emplace_back(e.x() / ax, e.y() / ay);
    width_sum += std::abs(t25 - t75);
  }
  // A circle (centre x, y; radius rho) through the crossings, by Gauss-Newton, with a prior rho ~ 1; once more
  // without the crossings that miss it by more than kEdgeOutlierPx (another ball's edge, a highlight).
  const double scale = 0.5 * (ax + ay);  // normalized units to pixels
  Eigen::Vector3d x(0.0, 0.0, 1.0);
  Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
  double s2 = 0.0;
  std::vector<char> use(pts.size(), 1);
  for (int pass = 0; pass < 2; ++pass)
  {
    int n = 0;
    for (int it = 0; it < 5; ++it)
    {
      JtJ.setZero();
      Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
      double rr = 0.0;
      n = 0;
      for (std::size_t i = 0; i < pts.size(); ++i)
      {
        if (!use[i])
        {
          continue;
        }
        const Eigen::Vector2d q = pts[i] - x.head<2>();
        const double len = q.norm();
        if (len < 1e-9)
        {
          continue;
        }
        const Eigen::Vector3d J(-q.x() / len, -q.y() / len, -1.0);
        const double res = len - x.z();
        JtJ += J * J.transpose();
        Jtr += J * res;
        rr += res * res;
        ++n;
      }
      if (n < kEdgeMinPoints)
      {
        return false;
      }
      s2 = rr / (n - 3);
      // The prior, weighted as if it were measured with the crossings' own spread.
      const double w = s2 / (kEdgeRadiusPrior * kEdgeRadiusPrior);
      JtJ(2, 2) += w;
      Jtr(2) += w * (x.z() - 1.0);
      const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
      if (!step.allFinite())
      {
        return false;
      }
      x += step;
      if (step.norm() * scale < 1e-3)
      {
        break;  // converged to a thousandth of a pixel
      }
    }
    if (pass == 0)
    {
      for (std::size_t i = 0; i < pts.size(); ++i)
      {
        use[i] = std::abs((pts[i] - x.head<2>()).norm() - x.z()) * scale <= kEdgeOutlierPx;
      }
    }
  }
  *width_px = width_sum / std::max<std::size_t>(1, pts.size());
  const Eigen::Matrix3d cov =
      JtJ.inverse() * s2 * std::max(1.0, *width_px) * kEdgeCorrelation * (whole ? 1.0 : kEdgePartialFactor);
  *centre = c0 + Eigen::Vector2d(x.x() * ax, x.y() * ay);
  *sigma = Eigen::Vector2d(std::sqrt(cov(0, 0)) * ax, std::sqrt(cov(1, 1)) * ay);
  return centre->allFinite() && sigma->allFinite() && std::abs(x.z() - 1.0) < 0.2;
}

// A ball mostly outside the image is left out: its arc is too short to say where its centre is.
constexpr double kMinVisibleShare = 0.4;

// The number of pixel centres of the image (cols x rows) inside the ellipse centred at uv with semi-axes ax, ay.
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

// projectSphere's radii are the cone's angular radius, tan(alpha), times the focal length: the disc a sphere
// on the optical axis projects to. Off the axis, at angle theta, the cone cuts the image plane in an ellipse
// with semi-axes sin(alpha) cos(alpha) / (cos^2 theta - sin^2 alpha) and sin(alpha) / sqrt(cos^2 theta -
// sin^2 alpha): an area larger by cos^3 alpha / (cos^2 theta - sin^2 alpha)^(3/2), about 1 / cos^3 theta (1.2 at
// 20 degrees), which is what a blob's pixel count is compared with.
double ellipseAreaFactor(const StereoRig& rig, int cam, const Eigen::Vector3d& p, double radius)
{
  double depth = 0.0;
  rig.project(cam, p, &depth);
  const double d = (p - rig.centre(cam)).norm();
  const double cos_theta = depth / d, sin_alpha = radius / d;
  const double cos2_alpha = 1.0 - sin_alpha * sin_alpha;
  const double denom = cos_theta * cos_theta - sin_alpha * sin_alpha;
  return denom > 0.0 ? std::pow(cos2_alpha / denom, 1.5) : 1.0;
}

// The start of the fit: the rigid alignment (Kabsch) of the model's centres to the measured ones triangulated.
// Closed form, so a GA pose tens of degrees off still starts the Gauss-Newton steps near the optimum; `fallback`
// where it is not finite.
Pose kabschStart(const StereoRig& rig, const std::vector<SphereMeasurement>& m, const Pose& fallback)
{
  Eigen::Matrix3Xd src(3, m.size()), dst(3, m.size());
  for (std::size_t j = 0; j < m.size(); ++j)
  {
    src.col(static_cast<Eigen::Index>(j)) = m[j].center;
    dst.col(static_cast<Eigen::Index>(j)) = rig.triangulate(m[j].uv[0], m[j].uv[1]);
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
  if (!T.allFinite())
  {
    return fallback;
  }
  Pose p;
  p.q = Eigen::Quaterniond(Eigen::Matrix3d(T.topLeftCorner<3, 3>())).normalized();
  p.t = T.topRightCorner<3, 1>();
  return p;
}

// One Gauss-Newton solve of the weighted reprojection problem from `pose`; false if it is singular or not finite.
bool solveReprojection(const StereoRig& rig, const std::vector<SphereMeasurement>& m, Pose* pose)
{
  constexpr int kSteps = 8;
  for (int step = 0; step < kSteps; ++step)
  {
    const ReprojectionSystem s = reprojectionSystem(rig, m, *pose);
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(s.H);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
    {
      return false;
    }
    const Eigen::Matrix<double, 6, 1> d = -ldlt.solve(s.g);
    if (!d.allFinite())
    {
      return false;
    }
    pose->t += d.head<3>();
    const double angle = d.tail<3>().norm();
    if (angle > 0.0)
    {
      pose->q = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, d.tail<3>() / angle)) * pose->q).normalized();
    }
    if (d.head<3>().norm() < 1e-8 && angle < 1e-8)
    {
      break;
    }
  }
  return true;
}
}  // namespace

std::vector<SphereMeasurement> measureSpheres(const EvaluationSetup& setup, const LabelImage labels[2],
                                              const Pose& pose, const RefineParams& params)
{
  std::vector<SphereMeasurement> out;
  for (std::size_t k = 0; k < setup.spheres.size(); ++k)
  {
    const auto& sp = setup.spheres[k];
    const Eigen::Vector3d p = pose.apply(sp.center);
    SphereMeasurement m;
    m.sphere = static_cast<int>(k);
    m.center = sp.center;
    bool ok = true;
    for (int cam = 0; cam < 2 && ok; ++cam)
    {
      Eigen::Vector2d uv, conic;
      double rx, ry;
      if (!setup.rig.projectSphere(cam, p, sp.radius, &uv, &rx, &ry) || rx < 1.0 || ry < 1.0 ||
          !setup.rig.silhouetteCentre(cam, p, sp.radius, &conic))
      {
        ok = false;
        break;
      }
      // A ball cut by the image's border has a clipped blob whose centroid is pulled inwards: only the arc of its
      // outline inside the image locates it. (Off the axis the ellipse's long semi-axis exceeds the disc's radius
      // by about 1 / cos theta: 1.1 covers 25 degrees.)
      const cv::Mat& bits = labels[cam].bits;
      const double reach = 1.1 * std::max(rx, ry) + 1.0;
      const bool clipped = uv.x() - reach < 0.0 || uv.y() - reach < 0.0 || uv.x() + reach > bits.cols - 1 ||
                           uv.y() + reach > bits.rows - 1;
      Blob b = measureBlob(bits, sp.color_bit, uv, params.window_scale * rx, params.window_scale * ry);
      const double area_factor = ellipseAreaFactor(setup.rig, cam, p, sp.radius);
      const double equal_area = std::sqrt(area_factor);
      double expected = M_PI * rx * ry * area_factor;
      if (clipped)
      {
        // What of the ellipse lies in the image, and the outline without the pixels along the image's edge.
        expected = visibleArea(uv, rx * equal_area, ry * equal_area, bits.cols, bits.rows);
        b.rim.erase(std::remove_if(b.rim.begin(), b.rim.end(),
                                   [&](const auto& rp)
                                   {
                                     return rp.first.x() <= 0.0 || rp.first.y() <= 0.0 ||
                                            rp.first.x() >= bits.cols - 1 || rp.first.y() >= bits.rows - 1;
                                   }),
                    b.rim.end());
      }
      const double ratio = b.n / std::max(expected, 1.0);
      ok = expected >= kMinVisibleShare * M_PI * rx * ry * area_factor && ratio >= params.min_area_ratio &&
           ratio <= params.max_area_ratio;
      if (!ok)
      {
        break;
      }
      // The blob's centroid is its ellipse's centre, displaced from the projection of the sphere's centre
      // (the conic's shift, 1 / (1 - R^2 / z^2), different in each camera, so it biases disparity and depth):
      // take off the shift the current pose predicts, so that the fit sees the centres' projections.
      const double n2 = static_cast<double>(b.n) * b.n;
      const double shape = kAreaShift * std::max(0.0, std::abs(1.0 - ratio) - kAreaSlack);
      const Eigen::Vector2d shift(shape * rx, shape * ry);
      Eigen::Vector2d centre = b.centroid;
      Eigen::Vector2d sigma = (kRimFlipVariance * b.rim_moment / n2 + shift.cwiseAbs2()).cwiseSqrt();
      // The outline's sub-pixel edges, where the labels carry their colour image (refine.edges): the rays start at
      // the centroid of a whole blob, at the predicted centre of one partly hidden or clipped (a hidden part moves
      // the blob's centroid, not the edges that remain). Otherwise, a blob short of its ellipse: its visible arc
      // may locate the centre better than its centroid does. A clipped one: only its arc does.
      const bool whole = !clipped && ratio >= kArcBelowRatio;
      const cv::Mat& image = labels[cam].image;  // used only where it is the labels' own image: same size, 8-bit colour
      const bool have_image = !image.empty() && image.size() == bits.size() && image.depth() == CV_8U &&
                              (image.channels() == 3 || image.channels() == 4);
      Eigen::Vector2d edge_centre = Eigen::Vector2d::Zero(), edge_sigma = Eigen::Vector2d::Zero();
      Eigen::Vector2d arc_centre = Eigen::Vector2d::Zero(), arc_sigma = Eigen::Vector2d::Zero();
      double width = 0.0;
      if (params.edges && have_image &&
          fitEdges(image, b.rim, whole ? b.centroid : conic, rx * equal_area, ry * equal_area, whole, &edge_centre,
                   &edge_sigma, &width))
      {
        m.edge_width_px[cam] = width;
        m.variance_ratio[cam] = whole ? kEdgeVarianceRatio : kEdgePartialVarianceRatio;
        centre = edge_centre;
        sigma = edge_sigma;
      }
      else if (!whole && fitVisibleArc(b.rim, uv, rx * equal_area, ry * equal_area, &arc_centre, &arc_sigma) &&
               (clipped || arc_sigma.squaredNorm() < sigma.squaredNorm()))
      {
        centre = arc_centre;
        sigma = arc_sigma;
      }
      else if (clipped)
      {
        ok = false;
        break;
      }
      m.uv[cam] = centre - (conic - setup.rig.project(cam, p));
      m.sigma_px[cam] = sigma;
      // A floor: a blob is never located better than its pixels' own quantization allows.
      m.sigma_px[cam] = m.sigma_px[cam].cwiseMax(0.02);
    }
    if (ok)
    {
      if (m.edge_width_px[0] > 0.0 && m.edge_width_px[1] > 0.0)
      {
        m.camera_correlation = kEdgeCameraCorrelation;
      }
      out.push_back(m);
    }
  }
  return out;
}

ReprojectionSystem reprojectionSystem(const StereoRig& rig, const std::vector<SphereMeasurement>& m, const Pose& pose)
{
  ReprojectionSystem s;
  const Eigen::Matrix3d R = pose.q.normalized().toRotationMatrix();
  constexpr double h = 1e-6;  // metres: the forward difference of the projection
  for (const SphereMeasurement& sm : m)
  {
    const Eigen::Vector3d q = R * sm.center;
    const Eigen::Vector3d p = q + pose.t;
    Eigen::Matrix<double, 3, 6> dp;  // d p / d(dt, dtheta): [I, -[q]x]
    dp.leftCols<3>().setIdentity();
    dp.rightCols<3>() << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;
    Eigen::Matrix<double, 2, 6> J[2];
    Eigen::Vector2d r[2];
    for (int cam = 0; cam < 2; ++cam)
    {
      const Eigen::Vector2d uv = rig.project(cam, p);
      Eigen::Matrix<double, 2, 3> dpi;
      for (int a = 0; a < 3; ++a)
      {
        Eigen::Vector3d pa = p;
        pa[a] += h;
        dpi.col(a) = (rig.project(cam, pa) - uv) / h;
      }
      J[cam] = dpi * dp;
      r[cam] = uv - sm.uv[cam];
    }
    // Per image axis, the ball's two measurements (left, right). The fit weighs them as independent, W = diag(1 /
    // sigma^2); their errors' covariance S has the correlation camera_correlation, which the sandwich's middle,
    // sum J^T W S W J, carries into the pose's covariance (not into the fit: weighting by it moved the fitted
    // poses further from the truth on renders).
    const double rho = std::min(0.95, std::max(0.0, sm.camera_correlation));
    for (int axis = 0; axis < 2; ++axis)
    {
      const double s0 = sm.sigma_px[0][axis], s1 = sm.sigma_px[1][axis];
      const Eigen::Vector2d w(1.0 / (s0 * s0), 1.0 / (s1 * s1));
      Eigen::Matrix2d S;
      const double e0 = s0 * std::sqrt(sm.variance_ratio[0]), e1 = s1 * std::sqrt(sm.variance_ratio[1]);
      S << e0 * e0, rho * e0 * e1, rho * e0 * e1, e1 * e1;
      Eigen::Matrix<double, 2, 6> Ja;
      Ja.row(0) = J[0].row(axis);
      Ja.row(1) = J[1].row(axis);
      const Eigen::Vector2d ra(r[0][axis], r[1][axis]);
      const Eigen::Matrix<double, 6, 2> JtW = Ja.transpose() * w.asDiagonal();
      s.H += JtW * Ja;
      s.meat += JtW * S * JtW.transpose();
      s.g += JtW * ra;
      s.chi2 += ra.dot(w.cwiseProduct(ra));
      (axis == 0 ? s.common_u : s.common_v) += JtW * Eigen::Vector2d(1.0, 1.0);
      if (axis == 0)
      {
        s.common_disparity += JtW.col(0);
      }
    }
    s.residuals += 4;
  }
  return s;
}

RefineResult refineByCentroids(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& start,
                               const RefineParams& params)
{
  RefineResult res;
  res.pose = start;
  Pose pose = start;
  std::vector<SphereMeasurement> m;
  // The passes before the last bring the pose near by the blobs' centroids; the last one measures the outlines'
  // sub-pixel edges (refine.edges) at that pose, which is where their rays are radial, at a third of the cost.
  RefineParams coarse = params;
  coarse.edges = false;
  for (int it = 0; it < params.iterations; ++it)
  {
    m = measureSpheres(setup, labels, pose, it + 1 < params.iterations ? coarse : params);
    Pose fit;
    for (;;)
    {
      if (m.size() < 3)
      {
        return res;  // too few spheres seen cleanly: the pose would be ill-posed
      }
      fit = kabschStart(setup.rig, m, pose);
      if (!solveReprojection(setup.rig, m, &fit) || !fit.t.allFinite())
      {
        return res;
      }
      // Each sphere's miss across the line of sight, in metres at its depth, in the worse of the two images.
      std::size_t worst = 0;
      double worst_m = -1.0, sum_m2 = 0.0;
      for (std::size_t j = 0; j < m.size(); ++j)
      {
        const Eigen::Vector3d p = fit.apply(m[j].center);
        double miss = 0.0;
        for (int cam = 0; cam < 2; ++cam)
        {
          double depth = 0.0;
          const Eigen::Vector2d r = setup.rig.project(cam, p, &depth) - m[j].uv[cam];
          const double metres = r.norm() * depth / setup.rig.fx(cam);
          miss = std::max(miss, metres);
          sum_m2 += metres * metres;
        }
        if (miss > worst_m)
        {
          worst_m = miss;
          worst = j;
        }
      }
      if (worst_m <= params.max_residual_m)
      {
        res.rms_m = std::sqrt(sum_m2 / (2.0 * m.size()));
        break;
      }
      m.erase(m.begin() + static_cast<std::ptrdiff_t>(worst));
    }
    pose = fit;
  }
  res.pose = pose;
  res.ok = true;
  res.spheres_used = static_cast<int>(m.size());
  for (const SphereMeasurement& sm : m)
  {
    res.spheres_kept.push_back(sm.sphere);
  }
  res.measurements = std::move(m);
  return res;
}

}  // namespace stereo_ga_pose
