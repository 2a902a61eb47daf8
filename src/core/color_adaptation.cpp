#include "stereo_ga_pose/core/color_adaptation.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stereo_ga_pose
{
namespace
{
// The circular mean hue of the pixels the class (its window widened by `slack` each side) accepts; NaN with fewer
// than `min_pixels`.
double meanHue(const std::vector<cv::Vec3b>& rgb, const ColorClass& c, double slack, int min_pixels)
{
  ColorClass wide = c;
  const double width = hueWrap360(c.hue_hi_deg - c.hue_lo_deg);
  if (width + 2.0 * slack < 360.0)
  {
    wide.hue_lo_deg = static_cast<float>(hueWrap360(c.hue_lo_deg - slack));
    wide.hue_hi_deg = static_cast<float>(hueWrap360(c.hue_hi_deg + slack));
  }
  else
  {
    wide.hue_lo_deg = 0.0f;
    wide.hue_hi_deg = 360.0f;
  }
  double sx = 0.0, sy = 0.0;
  int n = 0;
  for (const cv::Vec3b& p : rgb)
  {
    const Hsv h = hsvFromRgb(p[0], p[1], p[2]);
    if (!wide.matches(h))
    {
      continue;
    }
    sx += std::cos(h.h * M_PI / 180.0);
    sy += std::sin(h.h * M_PI / 180.0);
    ++n;
  }
  if (n < min_pixels)
  {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return hueWrap360(std::atan2(sy, sx) * 180.0 / M_PI);
}
}  // namespace

ColorAdapter::ColorAdapter(std::vector<ColorClass> base)
    : base_(std::move(base)),
      current_(base_),
      reference_(base_.size(), std::numeric_limits<double>::quiet_NaN()),
      offset_(base_.size(), 0.0),
      built_(base_.size(), 0.0)
{
}

bool ColorAdapter::update(const std::vector<ColorSamples>& samples, const ColorAdaptParams& params)
{
  for (std::size_t c = 0; c < base_.size() && c < samples.size(); ++c)
  {
    const double hue = meanHue(samples[c].inner, current_[c], kSlackDeg, kMinPixels);
    if (!std::isfinite(hue))
    {
      continue;
    }
    if (!std::isfinite(reference_[c]))
    {
      reference_[c] = hue;  // what the balls look like under the light the model's windows were set for
      continue;
    }
    const double drift = hueWrap180(hue - reference_[c]);
    offset_[c] += params.adapt_rate * (drift - offset_[c]);
    offset_[c] = std::max(-params.adapt_max_deg, std::min(params.adapt_max_deg, offset_[c]));
  }
  bool moved = false;
  for (std::size_t c = 0; c < offset_.size(); ++c)
  {
    moved = moved || std::abs(offset_[c] - built_[c]) >= 0.25;
  }
  if (moved)
  {
    apply();
  }
  return moved;
}

bool ColorAdapter::reset()
{
  const bool turned = std::any_of(built_.begin(), built_.end(), [](double o) { return o != 0.0; });
  std::fill(reference_.begin(), reference_.end(), std::numeric_limits<double>::quiet_NaN());
  std::fill(offset_.begin(), offset_.end(), 0.0);
  apply();
  return turned;
}

double ColorAdapter::largestOffsetDeg() const
{
  double m = 0.0;
  for (double o : offset_)
  {
    m = std::max(m, std::abs(o));
  }
  return m;
}

void ColorAdapter::apply()
{
  for (std::size_t c = 0; c < base_.size(); ++c)
  {
    current_[c] = base_[c];
    built_[c] = offset_[c];
    const bool full =
        hueWrap360(base_[c].hue_hi_deg - base_[c].hue_lo_deg) == 0.0 && base_[c].hue_hi_deg != base_[c].hue_lo_deg;
    if (offset_[c] != 0.0 && !full)
    {
      current_[c].hue_lo_deg = static_cast<float>(hueWrap360(base_[c].hue_lo_deg + offset_[c]));
      current_[c].hue_hi_deg = static_cast<float>(hueWrap360(base_[c].hue_hi_deg + offset_[c]));
    }
  }
}

}  // namespace stereo_ga_pose
