#include "stereo_ga_pose/core/color_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/statistics.h"

namespace stereo_ga_pose
{
namespace
{
cv::Vec3b rgbAt(const cv::Mat& img, PixelOrder order, int u, int v)
{
  const std::uint8_t* p = img.ptr<std::uint8_t>(v) + static_cast<std::size_t>(u) * img.channels();
  const bool bgr = order == PixelOrder::BGR || order == PixelOrder::BGRA;
  return bgr ? cv::Vec3b(p[2], p[1], p[0]) : cv::Vec3b(p[0], p[1], p[2]);
}

double matchShare(const ColorClass& c, const std::vector<cv::Vec3b>& px)
{
  if (px.empty())
  {
    return 0.0;
  }
  std::size_t n = 0;
  for (const cv::Vec3b& p : px)
  {
    n += c.matchesRgb(p[0], p[1], p[2]);
  }
  return static_cast<double>(n) / static_cast<double>(px.size());
}

// A hue window on the circle: from lo, counter-clockwise, to hi.
struct Arc
{
  double lo, hi;  // lo + [0, width], in degrees, lo in [0, 360)
  double width() const { return hueWrap360(hi - lo); }
};

// Whether two closed arcs share a hue: one starts inside the other.
bool intersect(const Arc& a, const Arc& b)
{
  return hueWrap360(b.lo - a.lo) <= a.width() || hueWrap360(a.lo - b.lo) <= b.width();
}
}  // namespace

std::vector<ColorClass> ColorCalibration::colors() const
{
  std::vector<ColorClass> c;
  for (const ColorFit& f : fits)
  {
    c.push_back(f.after);
  }
  return c;
}

void sampleAtPose(const ObjectModel& model, const StereoRig& rig, const cv::Mat images[2], PixelOrder order,
                  const Pose& search_pose, std::vector<ColorSamples>* samples)
{
  ObjectModel dense = model;
  dense.sampling.inner_points = 96;
  dense.sampling.outer_points = 96;
  dense.sampling.inner_radii = {0.2, 0.4, 0.6, 0.8};
  dense.sampling.outer_radii = {1.35, 1.6, 1.9};
  const EvaluationSetup setup = EvaluationSetup::build(dense, rig);
  LabelImage labels[2];
  for (int cam = 0; cam < 2; ++cam)
  {
    labels[cam].bits = cv::Mat::zeros(images[cam].rows, images[cam].cols, CV_8UC1);
  }
  std::vector<EvaluationPoint> points;
  countPose(setup, labels, search_pose, &points);
  sampleAtPoints(model, images, order, points, samples);
}

void sampleAtPoints(const ObjectModel& model, const cv::Mat images[2], PixelOrder order,
                    const std::vector<EvaluationPoint>& points, std::vector<ColorSamples>* samples)
{
  samples->resize(model.colors.size());
  for (const EvaluationPoint& p : points)
  {
    if (!p.in_image)
    {
      continue;
    }
    ColorSamples& s = (*samples)[static_cast<std::size_t>(model.spheres[static_cast<std::size_t>(p.sphere)].color)];
    (p.inner ? s.inner : s.ring).push_back(rgbAt(images[p.camera], order, p.u, p.v));
  }
}

void sampleInBox(const cv::Mat& image, PixelOrder order, const cv::Rect& box, ColorSamples* samples)
{
  const cv::Rect in_image = box & cv::Rect(0, 0, image.cols, image.rows);
  if (box.width <= 0 || box.height <= 0 || in_image.area() == 0)
  {
    char buf[160];
    std::snprintf(buf, sizeof buf, "box [%d, %d, %d, %d] (x, y, width, height) does not overlap the %dx%d image", box.x,
                  box.y, box.width, box.height, image.cols, image.rows);
    throw InputError(buf);
  }
  const double cx = box.x + 0.5 * (box.width - 1), cy = box.y + 0.5 * (box.height - 1);
  const double rx = 0.5 * box.width, ry = 0.5 * box.height;
  const int reach = static_cast<int>(std::ceil(1.9 * std::max(rx, ry)));
  for (int v = static_cast<int>(cy) - reach; v <= static_cast<int>(cy) + reach; ++v)
  {
    for (int u = static_cast<int>(cx) - reach; u <= static_cast<int>(cx) + reach; ++u)
    {
      if (u < 0 || v < 0 || u >= image.cols || v >= image.rows)
      {
        continue;
      }
      const double r = std::hypot((u - cx) / rx, (v - cy) / ry);
      if (r <= 0.6)
      {
        samples->inner.push_back(rgbAt(image, order, u, v));
      }
      else if (r >= 1.35 && r <= 1.9)
      {
        samples->ring.push_back(rgbAt(image, order, u, v));
      }
    }
  }
}

ColorCalibration fitColors(const ObjectModel& model, const std::vector<ColorSamples>& samples,
                           const ColorCalibrationOptions& o)
{
  if (samples.size() != model.colors.size())
  {
    throw ConfigError("colour calibration: " + std::to_string(samples.size()) + " sample sets for " +
                      std::to_string(model.colors.size()) + " model colours");
  }
  ColorCalibration out;
  std::vector<Arc> cores;  // the trimmed hue range of each colour, before margins
  for (std::size_t c = 0; c < model.colors.size(); ++c)
  {
    const ColorSamples& s = samples[c];
    ColorFit f;
    f.name = model.colors[c].name;
    f.before = model.colors[c];
    f.inner_pixels = static_cast<int>(s.inner.size());
    f.ring_pixels = static_cast<int>(s.ring.size());
    // Hue statistics from the pixels that have a reliable hue.
    std::vector<Hsv> hsv;
    for (const cv::Vec3b& p : s.inner)
    {
      const Hsv h = hsvFromRgb(p[0], p[1], p[2]);
      if (h.hue_defined && h.s >= o.min_saturation_floor && h.v >= o.min_value_floor)
      {
        hsv.push_back(h);
      }
    }
    if (static_cast<int>(hsv.size()) < o.min_pixels)
    {
      throw ConfigError("colour '" + f.name + "': " + std::to_string(hsv.size()) +
                        " saturated pixels inside its balls, at least " + std::to_string(o.min_pixels) +
                        " needed (is the ball in view, lit, and not grey?)");
    }
    double sx = 0.0, sy = 0.0;
    for (const Hsv& h : hsv)
    {
      sx += std::cos(h.h * M_PI / 180.0);
      sy += std::sin(h.h * M_PI / 180.0);
    }
    const double mean = hueWrap360(std::atan2(sy, sx) * 180.0 / M_PI);
    std::vector<double> dev;
    for (const Hsv& h : hsv)
    {
      dev.push_back(hueWrap180(h.h - mean));
    }
    const double lo = percentile(dev, o.hue_trim), hi = percentile(dev, 1.0 - o.hue_trim);
    cores.push_back({hueWrap360(mean + lo), hueWrap360(mean + hi)});
    f.after.name = f.name;
    f.after.hue_lo_deg = static_cast<float>(hueWrap360(mean + lo - o.hue_margin_deg));
    f.after.hue_hi_deg = static_cast<float>(hueWrap360(mean + hi + o.hue_margin_deg));
    // Gates from the pixels inside the window.
    std::vector<double> sat, val;
    for (const Hsv& h : hsv)
    {
      if (hueInWindow(h.h, f.after.hue_lo_deg, f.after.hue_hi_deg))
      {
        sat.push_back(h.s);
        val.push_back(h.v);
      }
    }
    f.after.min_saturation =
        static_cast<float>(std::max(o.min_saturation_floor, o.gate_margin * percentile(sat, o.gate_quantile)));
    f.after.min_value =
        static_cast<float>(std::max(o.min_value_floor, o.gate_margin * percentile(val, o.gate_quantile)));
    // The background ring must stay unmatched: raise the S gate above all but max_ring_match of the ring pixels
    // in the window, as long as most of the inner pixels stay above it.
    if (matchShare(f.after, s.ring) > o.max_ring_match)
    {
      std::vector<double> ring_sat;
      for (const cv::Vec3b& p : s.ring)
      {
        const Hsv h = hsvFromRgb(p[0], p[1], p[2]);
        if (h.hue_defined && h.v >= f.after.min_value && hueInWindow(h.h, f.after.hue_lo_deg, f.after.hue_hi_deg))
        {
          ring_sat.push_back(h.s);
        }
      }
      const double keep =
          static_cast<double>(s.ring.size()) * o.max_ring_match / std::max<std::size_t>(1, ring_sat.size());
      const double gate = std::min(0.99, percentile(ring_sat, 1.0 - keep) + 0.01);
      const double inner_median = percentile(sat, 0.5);
      if (gate < inner_median)
      {
        f.after.min_saturation = static_cast<float>(std::max<double>(f.after.min_saturation, gate));
      }
      else
      {
        f.note = "the background around it has the same hue and saturation; gate left at the inner pixels'";
      }
    }
    f.inner_match_before = matchShare(f.before, s.inner);
    f.ring_match_before = matchShare(f.before, s.ring);  // the after shares follow the overlap split below
    out.fits.push_back(f);
  }
  // Colours must not share hues: where only the margins overlap, the boundary goes midway between the cores;
  // overlapping cores cannot be separated by hue.
  for (std::size_t a = 0; a < out.fits.size(); ++a)
  {
    for (std::size_t b = a + 1; b < out.fits.size(); ++b)
    {
      ColorClass& ca = out.fits[a].after;
      ColorClass& cb = out.fits[b].after;
      if (!intersect({ca.hue_lo_deg, ca.hue_hi_deg}, {cb.hue_lo_deg, cb.hue_hi_deg}))
      {
        continue;
      }
      if (intersect(cores[a], cores[b]))
      {
        char buf[300];
        std::snprintf(buf, sizeof buf,
                      "colours '%s' and '%s' overlap in hue (%.0f-%.0f and %.0f-%.0f degrees inside the balls): "
                      "no window separates them; check the boxes or the pose, or use balls of other colours",
                      ca.name.c_str(), cb.name.c_str(), cores[a].lo, cores[a].hi, cores[b].lo, cores[b].hi);
        throw ConfigError(buf);
      }
      // Which way round: the gap from a's core end to b's core start, or from b's end to a's start.
      const double gap_ab = hueWrap360(cores[b].lo - cores[a].hi), gap_ba = hueWrap360(cores[a].lo - cores[b].hi);
      if (gap_ab <= gap_ba)
      {
        const double mid = hueWrap360(cores[a].hi + 0.5 * gap_ab);
        ca.hue_hi_deg = static_cast<float>(hueWrap360(mid - 0.5));
        cb.hue_lo_deg = static_cast<float>(hueWrap360(mid + 0.5));
      }
      else
      {
        const double mid = hueWrap360(cores[b].hi + 0.5 * gap_ba);
        cb.hue_hi_deg = static_cast<float>(hueWrap360(mid - 0.5));
        ca.hue_lo_deg = static_cast<float>(hueWrap360(mid + 0.5));
      }
      out.fits[a].note += (out.fits[a].note.empty() ? "" : "; ") + std::string("window split with '") + cb.name + "'";
      out.fits[b].note += (out.fits[b].note.empty() ? "" : "; ") + std::string("window split with '") + ca.name + "'";
    }
  }
  for (std::size_t c = 0; c < out.fits.size(); ++c)
  {
    out.fits[c].inner_match_after = matchShare(out.fits[c].after, samples[c].inner);
    out.fits[c].ring_match_after = matchShare(out.fits[c].after, samples[c].ring);
  }
  return out;
}

cv::Mat greyWorldBalanced(const cv::Mat& bgr)
{
  const cv::Scalar m = cv::mean(bgr);
  const double grey = (m[0] + m[1] + m[2]) / 3.0;
  std::vector<cv::Mat> ch;
  cv::split(bgr, ch);
  for (int c = 0; c < 3 && c < static_cast<int>(ch.size()); ++c)
  {
    ch[static_cast<std::size_t>(c)].convertTo(ch[static_cast<std::size_t>(c)], CV_8U, m[c] > 0.5 ? grey / m[c] : 1.0);
  }
  cv::Mat out;
  cv::merge(ch, out);
  return out;
}

ObjectModel widenedColors(const ObjectModel& model, double hue_deg, double saturation_scale)
{
  ObjectModel m = model;
  for (ColorClass& c : m.colors)
  {
    const bool wraps = c.hue_lo_deg > c.hue_hi_deg;
    const double width = wraps ? c.hue_hi_deg + 360.0 - c.hue_lo_deg : c.hue_hi_deg - c.hue_lo_deg;
    if (width + 2.0 * hue_deg >= 359.0)
    {
      c.hue_lo_deg = 0.0f;
      c.hue_hi_deg = 360.0f;
    }
    else
    {
      c.hue_lo_deg = static_cast<float>(hueWrap360(c.hue_lo_deg - hue_deg));
      c.hue_hi_deg = static_cast<float>(hueWrap360(c.hue_hi_deg + hue_deg));
    }
    c.min_saturation = static_cast<float>(c.min_saturation * saturation_scale);
  }
  return m;
}

}  // namespace stereo_ga_pose
