#include "edges.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace stereo_ga_pose
{
namespace detail
{
namespace
{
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
// The profile's passes: the colour deep inside, then just inside the ramp, then the rim's own, unmixed.
constexpr int kEdgePasses = 3;
constexpr double kEdgeNearPx = 2.5;  // rim pixels this far off the predicted outline are not on it
constexpr int kEdgeMinPoints = 12;
constexpr std::size_t kEdgeMaxPoints = 48;
constexpr int kMaxSteps = 2 * static_cast<int>(kEdgeReach) + 1;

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

// The rim pixels on the predicted outline whose background side faces outwards (not an occluder's edge, whose
// background is on the inner side), at most kEdgeMaxPoints of them spread evenly by angle: neighbouring rim
// pixels' profiles overlap, so more of them add cost and little information. (The rim is in raster order, so
// every k-th of it would take one side of the ball.) One pixel per angular bin (a pseudo-angle, no
// trigonometry), the one nearest the bin's start; a bin's offset above 1 means it holds none.
struct RimBins
{
  std::array<Eigen::Vector2d, kEdgeMaxPoints> pixel;
  std::array<double, kEdgeMaxPoints> offset;
};

RimBins binRimPixels(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& rim, const Eigen::Vector2d& c0,
                     double ax, double ay)
{
  RimBins bins;
  bins.offset.fill(2.0);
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
      if (offset < bins.offset[k])
      {
        bins.offset[k] = offset;
        bins.pixel[k] = rp.first;
      }
    }
  }
  return bins;
}

// Where the profile `colour` (steps samples along a ray from inside the ball outwards) crosses half the ball's
// colour, and a quarter and three quarters of it (t50, t25, t75, in samples); false where it does not, or where
// the ball's and the background's colours are too close to tell.
//
// Each sample as the share of the ball's colour in a mix with the background's (linear: anti-aliasing and
// blur mix colours linearly, whatever the hue, the cast or the background's own tint). Which colour of the
// ball: the one at its rim, which shading makes darker or brighter than any colour inside (a Lambertian
// sphere's brightness changes fastest at its limb, and how, depends on the light and on the ball's direction
// from the camera). A first pass with the colour deep inside finds the ramp; the second reads the colour just
// inside it; the third unmixes the ramp's own samples (kEdgePasses).
bool profileCrossings(const Eigen::Vector3f* colour, int steps, double* t50, double* t25, double* t75)
{
  const Eigen::Vector3f outside = colour[steps - 1];
  Eigen::Vector3f ball = colour[0];
  bool found = false;
  for (int pass = 0; pass < kEdgePasses; ++pass)
  {
    const Eigen::Vector3f span = ball - outside;
    if (span.norm() < kEdgeMinContrast)
    {
      found = false;
      break;
    }
    double share[kMaxSteps];
    const float inv = 1.0f / span.squaredNorm();
    for (int i = 0; i < steps; ++i)
    {
      share[i] = (colour[i] - outside).dot(span) * inv;
    }
    found = crossing(share, steps, 0.5, t50) && crossing(share, steps, 0.75, t75) && crossing(share, steps, 0.25, t25);
    if (!found || pass + 1 == kEdgePasses)
    {
      break;
    }
    if (pass == 0)
    {
      const double inner = std::max(0.0, *t50 - std::max(1.0, 2.0 * std::abs(*t25 - *t75)));
      const int i0 = std::min(steps - 2, static_cast<int>(inner));
      ball = colour[i0] + static_cast<float>(inner - i0) * (colour[i0 + 1] - colour[i0]);
      continue;
    }
    // The rim's own colour. Shading scales the ball's colour and keeps its direction u, so each ramp sample is
    // c - c_out = a k u - a c_out: coverage a, the rim's brightness k. Off u only the background's part is left,
    // so a is read there, and k from a and the part along u, by least squares over the ramp (shares 0.1-0.9)
    // (docs/method.md, "The rim's colour, unmixed").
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
  return found;
}

// A circle (centre x, y; radius rho) through the crossings `pts` (normalized: the predicted ellipse is the unit
// circle; `scale` turns its units into pixels), by Gauss-Newton, with a prior rho ~ 1; once more without the
// crossings that miss it by more than kEdgeOutlierPx (another ball's edge, a highlight). `x`, the normal
// equations `JtJ` and the residual variance `s2` of the last pass; false where too few crossings remain.
bool fitCircle(const std::vector<Eigen::Vector2d>& pts, double scale, Eigen::Vector3d* x_out, Eigen::Matrix3d* JtJ_out,
               double* s2_out)
{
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
  *x_out = x;
  *JtJ_out = JtJ;
  *s2_out = s2;
  return true;
}
}  // namespace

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
  const int steps = 2 * static_cast<int>(std::floor(reach)) + 1;
  const double half = 0.5 * (steps - 1);
  std::vector<Eigen::Vector2d> pts;  // crossings, in the normalized frame (predicted ellipse: unit circle at c0)
  pts.reserve(kEdgeMaxPoints);
  double width_sum = 0.0;
  const RimBins bins = binRimPixels(rim, c0, ax, ay);
  for (std::size_t k = 0; k < kEdgeMaxPoints; ++k)
  {
    if (bins.offset[k] > 1.0)
    {
      continue;  // no rim pixel in this bin
    }
    const Eigen::Vector2d& pixel = bins.pixel[k];
    const Eigen::Vector2d r = pixel - c0;
    const Eigen::Vector2d d = r.normalized();
    const Eigen::Vector2d a = pixel - half * d, b = pixel + half * d;
    if (!patch.inside(a.x(), a.y()) || !patch.inside(b.x(), b.y()))
    {
      continue;
    }
    Eigen::Vector3f colour[kMaxSteps];
    for (int i = 0; i < steps; ++i)
    {
      const Eigen::Vector2d q = a + i * d;
      colour[i] = patch.at(q.x(), q.y());
    }
    double t50 = 0.0, t25 = 0.0, t75 = 0.0;
    if (!profileCrossings(colour, steps, &t50, &t25, &t75))
    {
      continue;
    }
    const Eigen::Vector2d e = a + t50 * d - c0;
    pts.emplace_back(e.x() / ax, e.y() / ay);
    width_sum += std::abs(t25 - t75);
  }
  const double scale = 0.5 * (ax + ay);  // normalized units to pixels
  Eigen::Vector3d x;
  Eigen::Matrix3d JtJ;
  double s2 = 0.0;
  if (!fitCircle(pts, scale, &x, &JtJ, &s2))
  {
    return false;
  }
  *width_px = width_sum / std::max<std::size_t>(1, pts.size());
  const Eigen::Matrix3d cov =
      JtJ.inverse() * s2 * std::max(1.0, *width_px) * kEdgeCorrelation * (whole ? 1.0 : kEdgePartialFactor);
  *centre = c0 + Eigen::Vector2d(x.x() * ax, x.y() * ay);
  *sigma = Eigen::Vector2d(std::sqrt(cov(0, 0)) * ax, std::sqrt(cov(1, 1)) * ay);
  return centre->allFinite() && sigma->allFinite() && std::abs(x.z() - 1.0) < 0.2;
}

}  // namespace detail
}  // namespace stereo_ga_pose
