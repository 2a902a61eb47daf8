#include "stereo_ga_pose/core/color.h"

#include <algorithm>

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

}  // namespace stereo_ga_pose
