#include "outline.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "vector_clones.h"

namespace stereo_ga_pose
{
namespace detail
{
namespace
{
constexpr int kRays = 16;
constexpr double kStepCap = 45.0;  // a whole number: the steps are summed as integers
constexpr double kStepPx = 1.5;    // a limb's step is sharp: a wider straddle reads shading and texture

// The rays' directions, at namespace scope (a function's static would test its guard at every read), each
// coordinate in an array of its own: the ray points are computed 16 at a time, in vector registers.
struct Rays
{
  alignas(64) double x[kRays];
  alignas(64) double y[kRays];
};
Rays makeRays()
{
  Rays out;
  for (int k = 0; k < kRays; ++k)
  {
    const double a = 2.0 * M_PI * (k + 0.5) / kRays;
    out.x[k] = std::cos(a);
    out.y[k] = std::sin(a);
  }
  return out;
}
const Rays kRayDirs = makeRays();

// The nearest integer of a pixel coordinate (> -1024): std::lround is a library call, and this is in the inner loops.
inline int nearest(double v) { return static_cast<int>(v + 1024.5) - 1024; }

// The nearest pixel of each ray's point (c.x + ax e.x, c.y + ay e.y): one loop the compiler turns into vector
// operations (the same IEEE multiplies, adds and truncations as one point at a time).
struct RayPixels
{
  alignas(64) int x[kRays];
  alignas(64) int y[kRays];
};
inline void rayPixels(double cx, double cy, double ax, double ay, RayPixels* out)
{
  for (int k = 0; k < kRays; ++k)
  {
    out->x[k] = nearest(cx + ax * kRayDirs.x[k]);
    out->y[k] = nearest(cy + ay * kRayDirs.y[k]);
  }
}

// Vote peaks examined per wanted circle; radii tried at each, 8 % apart; the weakest gradient that votes (3 x 3
// Sobel, 4 times the step: a step of 15 in one channel).
constexpr int kPeaksPerCircle = 3;
constexpr double kRadiusStep = 1.08;
constexpr int kMinVoteGradient = 60;
constexpr double kApartRadii = 0.7;
// A circle within kApartRadii of a better one is the same unless their radii differ by kSameRadius or more; the
// best radius kNestedRatio or more outside a peak's best is tried too where it scores kNestedShare of it.
constexpr double kSameRadius = 0.25;
constexpr double kNestedRatio = 1.25;
constexpr double kNestedShare = 0.8;
constexpr unsigned kVoteShift = 1024;  // px: more than any radius voted for

// The vote cells (offsets into the votes, whose rows are `stride` apart) of radii r0, r0 + 1, ... (n of them) from
// (bx, by) along (ex, ey), -1 where a vote falls off the width x height votes: bx, by are offsets from the box's
// corner shifted by kVoteShift, so that the truncations round down. One loop of vector operations.
SGP_VECTOR_CLONES void voteCells(float bx, float by, float ex, float ey, int r0, int n, unsigned width, unsigned height,
                                 unsigned stride, int* cells)
{
  for (int i = 0; i < n; ++i)
  {
    const float rho = static_cast<float>(r0 + i);
    const float fu = bx + rho * ex, fv = by + rho * ey;
    const unsigned u = static_cast<unsigned>(static_cast<int>(fu)) - kVoteShift,
                   v = static_cast<unsigned>(static_cast<int>(fv)) - kVoteShift;
    const bool in = (fu >= 0.0f) & (fv >= 0.0f) & (u < width) & (v < height);  // no branch: one vector mask
    cells[i] = in ? static_cast<int>(v * stride + u) : -1;
  }
}

// The strongest channel's 3 x 3 Sobel gradient (gx, gy, gx^2 + gy^2; the first channel of the largest) of the n
// pixels from x0 on the row `mid` (CH bytes a pixel, colour first), between rows `up` and `down`: one loop of
// vector operations, the channel picked by masks instead of branches.
template <int CH>
__attribute__((always_inline)) inline void gradientRow(const std::uint8_t* __restrict up,
                                                       const std::uint8_t* __restrict mid,
                                                       const std::uint8_t* __restrict down, int x0, int n,
                                                       int* __restrict gxs, int* __restrict gys, int* __restrict mags)
{
  for (int i = 0; i < n; ++i)
  {
    const int x = x0 + i;
    int best_gx = 0, best_gy = 0, best = 0;
    for (int k = 0; k < 3; ++k)
    {
      const int l = (x - 1) * CH + k, c = x * CH + k, r = (x + 1) * CH + k;
      const int gx = (up[r] + 2 * mid[r] + down[r]) - (up[l] + 2 * mid[l] + down[l]);
      const int gy = (down[l] + 2 * down[c] + down[r]) - (up[l] + 2 * up[c] + up[r]);
      const int m = gx * gx + gy * gy;
      const bool take = m > best;
      best = take ? m : best;
      best_gx = take ? gx : best_gx;
      best_gy = take ? gy : best_gy;
    }
    gxs[i] = best_gx;
    gys[i] = best_gy;
    mags[i] = best;
  }
}

// The row loop for 3 and 4 bytes a pixel, one function each (target_clones takes no templates).
SGP_VECTOR_CLONES void gradientRow3(const std::uint8_t* up, const std::uint8_t* mid, const std::uint8_t* down, int x0,
                                    int n, int* gxs, int* gys, int* mags)
{
  gradientRow<3>(up, mid, down, x0, n, gxs, gys, mags);
}
SGP_VECTOR_CLONES void gradientRow4(const std::uint8_t* up, const std::uint8_t* mid, const std::uint8_t* down, int x0,
                                    int n, int* gxs, int* gys, int* mags)
{
  gradientRow<4>(up, mid, down, x0, n, gxs, gys, mags);
}
}  // namespace

SGP_VECTOR_CLONES double outlineSupport(const cv::Mat& image, const cv::Mat& bits, std::uint8_t bit,
                                        const Eigen::Vector2d& c, double rx, double ry,
                                        const std::vector<Eigen::Vector3d>* occluders)
{
  const int ch = image.channels();
  const double step = kStepPx;
  // One bit per ray whose outline crossing (with its straddle) or halfway point lies under an occluder.
  static_assert(kRays <= 32, "one bit per ray");
  unsigned hidden = 0;
  for (int k = 0; occluders && k < kRays; ++k)
  {
    const double ex = kRayDirs.x[k], ey = kRayDirs.y[k];
    for (const Eigen::Vector3d& o : *occluders)
    {
      const double reach = o.z() + step;
      const Eigen::Vector2d at(c.x() + rx * ex - o.x(), c.y() + ry * ey - o.y());
      const Eigen::Vector2d half(c.x() + 0.5 * rx * ex - o.x(), c.y() + 0.5 * ry * ey - o.y());
      if (at.squaredNorm() < reach * reach || half.squaredNorm() < o.z() * o.z())
      {
        hidden |= 1u << k;
      }
    }
  }
  // Every point inside both images (the usual case): no test per point.
  const double reach = std::max(rx, ry) + step + 1.0;
  const bool inside = c.x() - reach >= 0.0 && c.y() - reach >= 0.0 && c.x() + reach < bits.cols - 1 &&
                      c.y() + reach < bits.rows - 1 && c.x() + reach < image.cols - 1 && c.y() + reach < image.rows - 1;
  // The colour's share halfway in first: most ellipses a search tries lie off the colour, and end here, as soon as
  // more than half the rays shown are off it (in <= shown, so on < in / 2 whatever the rest read).
  const int shown = kRays - __builtin_popcount(hidden);
  RayPixels half;
  rayPixels(c.x(), c.y(), 0.5 * rx, 0.5 * ry, &half);
  int in = 0, on = 0;
  for (int k = 0; k < kRays; ++k)
  {
    if ((hidden >> k) & 1u)
    {
      continue;
    }
    const int xi = half.x[k], yi = half.y[k];
    if (inside || (xi >= 0 && yi >= 0 && xi < bits.cols && yi < bits.rows))
    {
      ++in;
      on += (bits.ptr<std::uint8_t>(yi)[xi] & bit) != 0 ? 1 : 0;
      if (2 * (in - on) > shown)
      {
        return 0.0;
      }
    }
  }
  if (2 * in < shown || 2 * on < in || in == 0)
  {
    return 0.0;
  }
  RayPixels p0s, p1s;
  rayPixels(c.x(), c.y(), rx - step, ry - step, &p0s);
  rayPixels(c.x(), c.y(), rx + step, ry + step, &p1s);
  int crossings = 0, contrast = 0;
  for (int k = 0; k < kRays; ++k)
  {
    if ((hidden >> k) & 1u)
    {
      continue;
    }
    const int x0 = p0s.x[k], y0 = p0s.y[k], x1 = p1s.x[k], y1 = p1s.y[k];
    if (inside || (x0 >= 0 && y0 >= 0 && x0 < image.cols && y0 < image.rows && x1 >= 0 && y1 >= 0 && x1 < image.cols &&
                   y1 < image.rows))
    {
      const std::uint8_t* p0 = image.ptr<std::uint8_t>(y0) + x0 * ch;
      const std::uint8_t* p1 = image.ptr<std::uint8_t>(y1) + x1 * ch;
      contrast += std::min(static_cast<int>(kStepCap),
                           std::abs(p0[0] - p1[0]) + std::abs(p0[1] - p1[1]) + std::abs(p0[2] - p1[2]));
      ++crossings;
    }
  }
  if (crossings == 0)
  {
    return 0.0;
  }
  return (static_cast<double>(on) / in) * contrast / (crossings * kStepCap);
}

void discsInFront(const std::vector<Eigen::Vector3d>& discs, const std::vector<double>& ranges, std::size_t k,
                  std::vector<Eigen::Vector3d>* out)
{
  out->clear();
  const Eigen::Vector3d& b = discs[k];
  for (std::size_t j = 0; j < discs.size() && b.z() > 0.0; ++j)
  {
    const Eigen::Vector3d& a = discs[j];
    if (j != k && a.z() > 0.0 && ranges[j] < ranges[k] && (a.head<2>() - b.head<2>()).norm() < a.z() + b.z())
    {
      out->push_back(a);
    }
  }
}

void sphereDisc(const EvaluationSetup& setup, const Pose& pose, int cam, std::size_t k, Eigen::Vector3d* disc,
                Eigen::Vector2d* radii, double* range)
{
  const auto& s = setup.spheres[k];
  const Eigen::Vector3d p = pose.apply(s.center);
  Eigen::Vector2d c;
  double rx = 0.0, ry = 0.0;
  const bool seen = setup.rig.projectSphere(cam, p, s.radius, &c, &rx, &ry);
  *disc = Eigen::Vector3d(c.x(), c.y(), seen ? std::max(rx, ry) : -1.0);
  *radii = Eigen::Vector2d(rx, ry);
  *range = (p - setup.rig.centre(cam)).norm();
}

OutlineCircle polishOutlineCircle(const cv::Mat& image, const cv::Mat& bits, std::uint8_t bit, OutlineCircle s,
                                  double r_min, double r_max)
{
  const auto at = [&](const Eigen::Vector2d& c, double r) { return outlineSupport(image, bits, bit, c, r, r); };
  s.radius_px = std::clamp(s.radius_px, r_min, r_max);
  s.support = at(s.c, s.radius_px);
  for (double step = std::max(1.0, s.radius_px / 8.0); step >= 0.5; step *= 0.5)
  {
    for (int moves = 0, moved = 1; moved && moves < 4; ++moves)
    {
      moved = 0;
      const Eigen::Vector2d c = s.c;
      const double r = s.radius_px;
      const std::array<std::pair<Eigen::Vector2d, double>, 6> tries = {{{c + Eigen::Vector2d(step, 0), r},
                                                                        {c - Eigen::Vector2d(step, 0), r},
                                                                        {c + Eigen::Vector2d(0, step), r},
                                                                        {c - Eigen::Vector2d(0, step), r},
                                                                        {c, std::min(r_max, r + step)},
                                                                        {c, std::max(r_min, r - step)}}};
      for (const auto& t : tries)
      {
        const double v = at(t.first, t.second);
        if (v > s.support)
        {
          s = {t.first, t.second, v};
          moved = 1;
        }
      }
    }
  }
  return s;
}

std::vector<OutlineCircle> findOutlineCircles(const cv::Mat& image, const cv::Mat& bits, std::uint8_t bit,
                                              const cv::Rect& box_in, double r_lo, double r_hi, double min_support,
                                              int max_circles)
{
  std::vector<OutlineCircle> out;
  const cv::Rect box = box_in & cv::Rect(1, 1, bits.cols - 2, bits.rows - 2);
  if (box.width < 3 || box.height < 3 || !(r_lo > 0.0) || r_hi < r_lo || max_circles <= 0)
  {
    return out;
  }
  const auto at = [&](const Eigen::Vector2d& c, double r) { return outlineSupport(image, bits, bit, c, r, r); };
  // Votes for centres: each pixel with a strong colour step (its strongest channel's 3 x 3 Sobel gradient) votes
  // for the points a radius away along its gradient, both ways (a ball can be darker or brighter than what is
  // behind it), for every radius in range. A ball's outline votes for one centre; texture scatters its votes.
  const int ch = image.channels();
  // The gradient over the box and a pixel around it, then only its ridges vote (a pixel at least as strong as its
  // two neighbours across the edge, as Canny thins): a blurred edge votes once, not once per pixel of its width.
  const cv::Rect grad_box =
      cv::Rect(box.x - 1, box.y - 1, box.width + 2, box.height + 2) & cv::Rect(1, 1, bits.cols - 2, bits.rows - 2);
  const int gw = grad_box.width, gh = grad_box.height;
  // Scratch kept from call to call (per thread): a large piece's box takes a few hundred kB, which fresh buffers
  // would fault in page by page every time.
  thread_local std::vector<int> gxs, gys, mags;
  thread_local cv::Mat votes, smooth;
  gxs.resize(static_cast<std::size_t>(gw * gh));
  gys.resize(gxs.size());
  mags.resize(gxs.size());
  for (int y = grad_box.y; y < grad_box.y + gh; ++y)
  {
    const std::size_t at = static_cast<std::size_t>((y - grad_box.y) * gw);
    (ch == 4 ? gradientRow4 : gradientRow3)(image.ptr<std::uint8_t>(y - 1), image.ptr<std::uint8_t>(y),
                                            image.ptr<std::uint8_t>(y + 1), grad_box.x, gw, gxs.data() + at,
                                            gys.data() + at, mags.data() + at);
  }
  votes.create(box.size(), CV_32F);
  votes.setTo(0.0f);
  float* const vote_rows = votes.ptr<float>(0);
  const unsigned vote_stride = static_cast<unsigned>(votes.step1());
  const unsigned width = static_cast<unsigned>(box.width), height = static_cast<unsigned>(box.height);
  const int r0 = static_cast<int>(std::floor(r_lo)), r1 = static_cast<int>(std::ceil(r_hi));
  const int n_radii = r1 - r0 + 1;
  thread_local std::vector<int> cells;
  cells.resize(static_cast<std::size_t>(n_radii));
  for (int y = std::max(box.y, grad_box.y + 1); y < std::min(box.y + box.height, grad_box.y + gh - 1); ++y)
  {
    for (int x = std::max(box.x, grad_box.x + 1); x < std::min(box.x + box.width, grad_box.x + gw - 1); ++x)
    {
      const int k = (y - grad_box.y) * gw + (x - grad_box.x);
      const int m = mags[static_cast<std::size_t>(k)];
      if (m < kMinVoteGradient * kMinVoteGradient)
      {
        continue;
      }
      const int gx = gxs[static_cast<std::size_t>(k)], gy = gys[static_cast<std::size_t>(k)];
      // The neighbours across the edge: the gradient's direction to the nearest 45 degrees.
      const int ax = std::abs(gx), ay = std::abs(gy);
      const int dx = 2 * ax > ay ? (gx > 0 ? 1 : -1) : 0;
      const int dy = 2 * ay > ax ? (gy > 0 ? 1 : -1) : 0;
      const int across = dy * gw + dx;
      if (mags[static_cast<std::size_t>(k + across)] > m || mags[static_cast<std::size_t>(k - across)] >= m)
      {
        continue;
      }
      const float norm = std::sqrt(static_cast<float>(m));
      const float ex = static_cast<float>(gx) / norm, ey = static_cast<float>(gy) / norm;
      // Offsets from the box's corner, shifted by kVoteShift so that every vote inside the box (and any a few
      // pixels out) rounds by truncation; the unsigned compare rejects the rest.
      const float bx = static_cast<float>(x - box.x) + kVoteShift + 0.5f,
                  by = static_cast<float>(y - box.y) + kVoteShift + 0.5f;
      // Each way along the gradient, out to the largest radius or until the votes leave the box: the pixel is in
      // the box, so a vote that leaves it never comes back (the votes move away monotonically, rounding too).
      for (const float sign : {-1.0f, 1.0f})
      {
        voteCells(bx, by, sign * ex, sign * ey, r0, n_radii, width, height, vote_stride, cells.data());
        for (int i = 0; i < n_radii && cells[static_cast<std::size_t>(i)] >= 0; ++i)
        {
          vote_rows[cells[static_cast<std::size_t>(i)]] += 1.0f;
        }
      }
    }
  }
  cv::blur(votes, smooth, cv::Size(3, 3));
  // The strongest local maxima on pixels of the colour, each given its best radius by the outline's support and
  // brought to its peak by polishOutlineCircle.
  struct Peak
  {
    int u, v;
    float votes;
  };
  std::vector<Peak> peaks;
  for (int v = 1; v + 1 < box.height; ++v)
  {
    for (int u = 1; u + 1 < box.width; ++u)
    {
      const float c = smooth.ptr<float>(v)[u];
      if (c <= 0.0f || (bits.ptr<std::uint8_t>(box.y + v)[box.x + u] & bit) == 0)
      {
        continue;
      }
      bool peak = true;
      for (int dv = -1; dv <= 1 && peak; ++dv)
      {
        for (int du = -1; du <= 1 && peak; ++du)
        {
          peak = (du == 0 && dv == 0) || smooth.ptr<float>(v + dv)[u + du] < c ||
                 (smooth.ptr<float>(v + dv)[u + du] == c && (dv > 0 || (dv == 0 && du > 0)));
        }
      }
      if (peak)
      {
        peaks.push_back({u, v, c});
      }
    }
  }
  const std::size_t wanted = static_cast<std::size_t>(kPeaksPerCircle * max_circles);
  if (peaks.size() > wanted)
  {
    std::partial_sort(peaks.begin(), peaks.begin() + static_cast<std::ptrdiff_t>(wanted), peaks.end(),
                      [](const Peak& a, const Peak& b) { return a.votes > b.votes; });
    peaks.resize(wanted);
  }
  const auto polish = [&](const OutlineCircle& s, double r_min)
  {
    const OutlineCircle best = polishOutlineCircle(image, bits, bit, s, r_min, r_hi);
    if (best.support >= min_support)
    {
      out.push_back(best);
    }
  };
  std::vector<std::pair<double, double>> scan;  // (radius, support), one peak's
  for (const Peak& p : peaks)
  {
    // The best radius about the peak, and the best of those well outside it: a shaded ball's shading can step as
    // sharply as its limb on the lit side, so the circle inside it may score as well as its outline.
    const Eigen::Vector2d c(box.x + p.u, box.y + p.v);
    OutlineCircle best{c, r_lo, -1.0};
    scan.clear();
    for (double r = r_lo; r <= r_hi * 1.0001; r *= kRadiusStep)
    {
      scan.emplace_back(r, at(c, r));
      if (scan.back().second > best.support)
      {
        best = {c, r, scan.back().second};
      }
    }
    OutlineCircle outer{c, 0.0, -1.0};
    for (const auto& [r, v] : scan)
    {
      if (r >= kNestedRatio * best.radius_px && v > outer.support)
      {
        outer = {c, r, v};
      }
    }
    polish(best, r_lo);
    if (outer.support >= kNestedShare * best.support)
    {
      polish(outer, kNestedRatio * best.radius_px);  // kept outside: the outline, not the shading again
    }
  }
  std::sort(out.begin(), out.end(),
            [](const OutlineCircle& a, const OutlineCircle& b) { return a.support > b.support; });
  std::vector<OutlineCircle> kept;
  for (const OutlineCircle& o : out)
  {
    if (static_cast<int>(kept.size()) >= max_circles)
    {
      break;
    }
    const bool near = std::any_of(kept.begin(), kept.end(),
                                  [&](const OutlineCircle& k) {
                                    return (k.c - o.c).norm() < kApartRadii * k.radius_px &&
                                           std::abs(o.radius_px / k.radius_px - 1.0) < kSameRadius;
                                  });
    if (!near)
    {
      kept.push_back(o);
    }
  }
  return kept;
}

}  // namespace detail
}  // namespace stereo_ga_pose
