#include "stereo_ga_pose/core/refinement.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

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
  // four neighbours are read rather than tested again.
  const int gw = u1 - u0 + 3, gh = v1 - v0 + 3;
  std::vector<std::uint8_t> grid(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh), 0);
  for (int v = v0; v <= v1; ++v)
  {
    const std::uint8_t* row = bits.ptr<std::uint8_t>(v);
    std::uint8_t* g = &grid[static_cast<std::size_t>(v - v0 + 1) * gw + 1];
    const double dv = (v - uv.y()) / wy;
    for (int u = u0; u <= u1; ++u)
    {
      const double du = (u - uv.x()) / wx;
      g[u - u0] = (row[u] & bit) && du * du + dv * dv <= 1.0 ? 1 : 0;
    }
  }
  double su = 0.0, sv = 0.0;
  for (int v = v0; v <= v1; ++v)
  {
    const std::uint8_t* g = &grid[static_cast<std::size_t>(v - v0 + 1) * gw + 1];
    for (int u = u0; u <= u1; ++u)
    {
      const std::uint8_t* c = g + (u - u0);
      if (!*c)
      {
        continue;
      }
      su += u - uv.x();
      sv += v - uv.y();
      ++b.n;
      const bool l = c[-1], r = c[1], t = c[-gw], d = c[gw];
      if (!l || !r || !t || !d)
      {
        b.rim.emplace_back(Eigen::Vector2d(u, v),
                           Eigen::Vector2d((l ? 0 : -1) + (r ? 0 : 1), (t ? 0 : -1) + (d ? 0 : 1)));
      }
    }
  }
  if (b.n > 0)
  {
    b.centroid = uv + Eigen::Vector2d(su / b.n, sv / b.n);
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
      // A blob short of its ellipse: its visible arc may locate the centre better than its centroid does. A clipped
      // one: only its arc does.
      Eigen::Vector2d arc_centre, arc_sigma;
      const bool arc = (clipped || ratio < kArcBelowRatio) &&
                       fitVisibleArc(b.rim, uv, rx * equal_area, ry * equal_area, &arc_centre, &arc_sigma);
      if (arc && (clipped || arc_sigma.squaredNorm() < sigma.squaredNorm()))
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
      const Eigen::Matrix<double, 2, 6> J = dpi * dp;
      const Eigen::Vector2d r = uv - sm.uv[cam];
      const Eigen::Vector2d w = sm.sigma_px[cam].cwiseAbs2().cwiseInverse();
      s.H += J.transpose() * w.asDiagonal() * J;
      s.g += J.transpose() * w.cwiseProduct(r);
      s.chi2 += r.dot(w.cwiseProduct(r));
      s.common_u += J.row(0).transpose() * w.x();
      s.common_v += J.row(1).transpose() * w.y();
      s.residuals += 2;
    }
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
  for (int it = 0; it < params.iterations; ++it)
  {
    m = measureSpheres(setup, labels, pose, params);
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
