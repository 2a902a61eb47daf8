// Online colour adaptation (colors.adapt, off by default): the hue windows follow the light. On a confident frame
// the hue the balls show (at their inner evaluation points, both images) is compared with the hue they showed on
// the first confident frame after the last reset; each colour's window, its width kept, turns by a smoothed share
// of that drift, never more than colors.adapt_max_deg from the model's window. When the target is lost the
// windows go back to the model's, so a wrong lock cannot walk them away.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "stereo_ga_pose/core/color.h"
#include "stereo_ga_pose/core/color_calibration.h"

namespace stereo_ga_pose
{
struct ColorAdaptParams
{
  bool adapt = false;
  double adapt_rate = 0.2;      // share of the measured drift taken per confident frame (exponential smoothing)
  double adapt_max_deg = 30.0;  // largest turn of a window from the model's, degrees
};

class ColorAdapter
{
 public:
  explicit ColorAdapter(std::vector<ColorClass> base = {});
  /// One confident frame: `samples[c].inner` holds the RGB of colour c's inner evaluation points (both images;
  /// sampleAtPoints).
  /// Pixels that fail the colour's S and V gates, or whose hue is more than kSlackDeg outside its current window
  /// (an occluder, the background), are left out; a colour with fewer than kMinPixels keeps its window. True when
  /// a window moved by at least a quarter degree since the last true: the labels must be recomputed.
  bool update(const std::vector<ColorSamples>& samples, const ColorAdaptParams& params);
  /// Back to the model's windows and no reference hue; true when a window was turned.
  bool reset();
  const std::vector<ColorClass>& colors() const { return current_; }
  /// Each colour's current turn, degrees (positive: towards higher hue).
  const std::vector<double>& offsetsDeg() const { return offset_; }
  double largestOffsetDeg() const;

  static constexpr double kSlackDeg = 20.0;
  static constexpr int kMinPixels = 8;

 private:
  void apply();
  std::vector<ColorClass> base_, current_;
  std::vector<double> reference_;  // hue on the first confident frame after a reset; NaN: none yet
  std::vector<double> offset_, built_;
};

}  // namespace stereo_ga_pose
