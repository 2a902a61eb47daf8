// Colour classes and the HSV colour test of the paper: a pixel matches a class when its hue lies in the
// class's (possibly wrapping) window and its saturation and value reach the class's minimums.
#pragma once

#include <cmath>
#include <cstdint>
#include <opencv2/core/matx.hpp>
#include <string>
#include <vector>

namespace stereo_ga_pose
{
/// HSV with the standard definition: V = max, S = (max - min) / max, H in degrees [0, 360) from the
/// max channel. Inputs are 8-bit channels; V and S are in [0, 1]. For grey pixels (max == min) the hue is
/// undefined: `hue_defined` is false and such a pixel never matches any colour class.
struct Hsv
{
  float h = 0.0f;
  float s = 0.0f;
  float v = 0.0f;
  bool hue_defined = false;
};

Hsv hsvFromRgb(std::uint8_t r, std::uint8_t g, std::uint8_t b);
/// The other way: HSV (hue in degrees, any value, wrapped; S and V in [0, 1]) to 8-bit BGR, rounded. For drawing
/// a colour class (markers, the debug overlay, rendered scenes).
cv::Vec3b bgrFromHsv(double h_deg, double s, double v);

/// True when `hue_deg` lies in [lo, hi] (inclusive); when lo > hi the window wraps through 0/360,
/// e.g. [340, 20] holds 350 and 10.
bool hueInWindow(float hue_deg, float lo_deg, float hi_deg);

/// Hue differences and hues, degrees: into (-180, 180] and into [0, 360).
inline double hueWrap180(double d)
{
  d = std::fmod(d, 360.0);
  d = d > 180.0 ? d - 360.0 : d;
  return d <= -180.0 ? d + 360.0 : d;
}
inline double hueWrap360(double d)
{
  d = std::fmod(d, 360.0);
  return d < 0.0 ? d + 360.0 : d;
}

struct ColorClass
{
  std::string name;
  float hue_lo_deg = 0.0f;
  float hue_hi_deg = 360.0f;
  float min_saturation = 0.0f;
  float min_value = 0.0f;

  bool matches(const Hsv& hsv) const
  {
    return hsv.hue_defined && hsv.s >= min_saturation && hsv.v >= min_value &&
           hueInWindow(hsv.h, hue_lo_deg, hue_hi_deg);
  }
  bool matchesRgb(std::uint8_t r, std::uint8_t g, std::uint8_t b) const { return matches(hsvFromRgb(r, g, b)); }
  /// The middle of the hue window in degrees, [0, 360) (through 0 for a wrapping window): the colour to draw.
  double hueCentreDeg() const
  {
    const double hi = hue_lo_deg > hue_hi_deg ? hue_hi_deg + 360.0 : hue_hi_deg;
    const double c = 0.5 * (hue_lo_deg + hi);
    return c >= 360.0 ? c - 360.0 : c;
  }
};

/// Two classes that label the same pixels: the same hue window and gates (names aside).
inline bool sameClassification(const ColorClass& a, const ColorClass& b)
{
  return a.hue_lo_deg == b.hue_lo_deg && a.hue_hi_deg == b.hue_hi_deg && a.min_saturation == b.min_saturation &&
         a.min_value == b.min_value;
}

/// The index of `c` in `classes`, appended when no class there classifies the same (sameClassification).
inline int addColorClass(std::vector<ColorClass>* classes, const ColorClass& c)
{
  for (std::size_t k = 0; k < classes->size(); ++k)
  {
    if (sameClassification((*classes)[k], c))
    {
      return static_cast<int>(k);
    }
  }
  classes->push_back(c);
  return static_cast<int>(classes->size()) - 1;
}

}  // namespace stereo_ga_pose
