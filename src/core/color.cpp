#include "stereo_ga_pose/core/color.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

namespace stereo_ga_pose
{
Hsv hsvFromRgb(std::uint8_t r, std::uint8_t g, std::uint8_t b)
{
  Hsv out;
  const int mx = std::max({r, g, b});
  const int mn = std::min({r, g, b});
  out.v = static_cast<float>(mx) / 255.0f;
  if (mx == 0)
  {
    return out;  // black: S = 0, hue undefined
  }
  const int delta = mx - mn;
  out.s = static_cast<float>(delta) / static_cast<float>(mx);
  if (delta == 0)
  {
    return out;  // grey: hue undefined
  }
  out.hue_defined = true;
  const float d = static_cast<float>(delta);
  float h;
  if (mx == r)
  {
    h = 60.0f * static_cast<float>(g - b) / d;
  }
  else if (mx == g)
  {
    h = 60.0f * (2.0f + static_cast<float>(b - r) / d);
  }
  else
  {
    h = 60.0f * (4.0f + static_cast<float>(r - g) / d);
  }
  if (h < 0.0f)
  {
    h += 360.0f;
  }
  out.h = h;
  return out;
}

bool hueInWindow(float hue_deg, float lo_deg, float hi_deg)
{
  if (lo_deg <= hi_deg)
  {
    return hue_deg >= lo_deg && hue_deg <= hi_deg;
  }
  return hue_deg >= lo_deg || hue_deg <= hi_deg;  // wraps through 0
}

cv::Vec3b bgrFromHsv(double h, double s, double v)
{
  h = std::fmod(std::fmod(h, 360.0) + 360.0, 360.0);
  const double c = v * s;
  const double x = c * (1 - std::abs(std::fmod(h / 60.0, 2.0) - 1));
  const double m = v - c;
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h / 60.0))
  {
    case 0:
      r = c, g = x;
      break;
    case 1:
      r = x, g = c;
      break;
    case 2:
      g = c, b = x;
      break;
    case 3:
      g = x, b = c;
      break;
    case 4:
      r = x, b = c;
      break;
    default:
      r = c, b = x;
      break;
  }
  const auto to8 = [](double f) { return cv::saturate_cast<std::uint8_t>(std::lround(255.0 * f)); };
  return cv::Vec3b(to8(b + m), to8(g + m), to8(r + m));
}

}  // namespace stereo_ga_pose
