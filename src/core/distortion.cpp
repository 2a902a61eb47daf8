#include "stereo_ga_pose/core/distortion.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
Distortion Distortion::fromCalibration(const CameraCalibration& c, const std::string& src)
{
  Distortion d;
  for (std::size_t i = 0; i < c.D.size(); ++i)
  {
    if (!std::isfinite(c.D[i]) || std::abs(c.D[i]) > 1e6)
    {
      throw ConfigError(src + ": distortion_coefficients.data[" + std::to_string(i) + "] is not a finite number " +
                        "of sane size");
    }
  }
  const auto length = [&](std::initializer_list<std::size_t> ok, const char* which)
  {
    for (std::size_t n : ok)
    {
      if (c.D.size() == n)
      {
        return;
      }
    }
    throw ConfigError(src + ": distortion_coefficients (D) for distortion_model '" + clipped(c.distortion_model) +
                      "' must " + "have " + which + " coefficients, got " + std::to_string(c.D.size()));
  };
  if (c.distortion_model == "plumb_bob")
  {
    if (!c.D.empty())
    {
      length({4, 5}, "4 or 5 (k1 k2 p1 p2 [k3])");
    }
    d.model = Model::kPlumbBob;
  }
  else if (c.distortion_model == "rational_polynomial")
  {
    if (!c.D.empty())
    {
      length({5, 8}, "5 or 8 (k1 k2 p1 p2 k3 [k4 k5 k6])");
    }
    d.model = Model::kRationalPolynomial;
  }
  else if (c.distortion_model == "equidistant")
  {
    if (!c.D.empty())
    {
      length({4}, "4 (k1 k2 k3 k4)");
    }
    d.model = Model::kEquidistant;
  }
  else if (!c.D.empty() || !c.distortion_model.empty())
  {
    throw ConfigError(src + ": unknown distortion_model '" + clipped(c.distortion_model) +
                      "' (expected plumb_bob, rational_polynomial or equidistant)");
  }
  std::copy(c.D.begin(), c.D.end(), d.k.begin());
  if (d.none())
  {
    d.model = Model::kNone;
  }
  return d;
}

bool Distortion::none() const
{
  return model == Model::kNone || std::all_of(k.begin(), k.end(), [](double v) { return v == 0.0; });
}

Eigen::Vector2d Distortion::apply(const Eigen::Vector2d& xy) const
{
  const double x = xy.x(), y = xy.y(), r2 = x * x + y * y;
  switch (model)
  {
    case Model::kNone:
      return xy;
    case Model::kEquidistant:
    {
      const double r = std::sqrt(r2), th = std::atan(r), t2 = th * th;
      const double thd = th * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
      const double s = r > 1e-12 ? thd / r : 1.0;
      return Eigen::Vector2d(x * s, y * s);
    }
    default:
    {
      double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
      radial /= 1.0 + r2 * (k[5] + r2 * (k[6] + r2 * k[7]));
      return Eigen::Vector2d(x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x),
                             y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y);
    }
  }
}

bool Distortion::undistort(const Eigen::Vector2d& target, Eigen::Vector2d* xy) const
{
  Eigen::Vector2d p = target;
  if (model == Model::kNone)
  {
    *xy = p;
    return true;
  }
  for (int it = 0; it < 50; ++it)
  {
    const Eigen::Vector2d f = apply(p) - target;
    if (f.norm() < 1e-13)
    {
      *xy = p;
      return true;
    }
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (apply(p + Eigen::Vector2d(h, 0)) - apply(p - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) = (apply(p + Eigen::Vector2d(0, h)) - apply(p - Eigen::Vector2d(0, h))) / (2 * h);
    const Eigen::Vector2d step = J.partialPivLu().solve(f);
    if (!step.allFinite())
    {
      return false;
    }
    p -= step;
  }
  *xy = p;
  return (apply(p) - target).norm() < 1e-9;
}

}  // namespace stereo_ga_pose
