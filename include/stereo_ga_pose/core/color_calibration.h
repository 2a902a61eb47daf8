// Colour calibration: fits each model colour's hue window and saturation/value gates to the pixels seen
// inside the balls (at a known pose, or inside boxes a user drew), checks them against the background ring
// around each ball and against each other, and writes the model back. Used by the `calibrate_colors` tool
// and the node's ~calibrate_colors service; ROS-free.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/color.h"
#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
/// The pixels of one colour: inside its balls (what the window must hold) and in the background ring around
/// them (what it must not).
struct ColorSamples
{
  std::vector<cv::Vec3b> inner, ring;  // RGB
};

struct ColorCalibrationOptions
{
  double hue_trim = 0.02;              // share of inner hues left out on each side of the window (speculars, rims)
  double hue_margin_deg = 6.0;         // added on each side of the trimmed range
  double gate_quantile = 0.03;         // S and V gates start from this quantile of the inner pixels...
  double gate_margin = 0.75;           // ...times this
  double min_saturation_floor = 0.15;  // gates never go below these (grey pixels have no reliable hue)
  double min_value_floor = 0.05;
  double max_ring_match = 0.02;  // share of a colour's background ring it may match; the S gate rises to keep it
  int min_pixels = 30;           // inner pixels per colour, over all views
};

struct ColorFit
{
  std::string name;
  ColorClass before, after;
  int inner_pixels = 0, ring_pixels = 0;
  /// Shares of the colour's inner and ring pixels each class matches.
  double inner_match_before = 0, inner_match_after = 0;
  double ring_match_before = 0, ring_match_after = 0;
  std::string note;  // what the fit had to give up, if anything
};

struct ColorCalibration
{
  std::vector<ColorFit> fits;  // one per model colour, in the model's order
  /// The model's colours refitted (the model itself when empty).
  std::vector<ColorClass> colors() const;
};

/// Pixels of each colour's balls at `search_pose` (the rig's search frame), both cameras: a dense version of
/// the model's evaluation pattern (inner points up to 0.8 of the projected radius, as the fitness, ring points
/// at 1.35-1.9). `samples` has one entry per model colour and is appended to.
void sampleAtPose(const ObjectModel& model, const StereoRig& rig, const cv::Mat images[2], PixelOrder order,
                  const Pose& search_pose, std::vector<ColorSamples>* samples);

/// The pixels under `points` (countPose's, for `model`'s spheres) that lie in their image: inner points into their
/// colour's `inner`, ring points into its `ring`. `samples` has one entry per model colour and is appended to.
void sampleAtPoints(const ObjectModel& model, const cv::Mat images[2], PixelOrder order,
                    const std::vector<EvaluationPoint>& points, std::vector<ColorSamples>* samples);

/// Pixels of one ball the user boxed in an image: inside the ellipse inscribed in 0.6 of the box, and the ring
/// between 1.35 and 1.9 of it. Throws InputError when the box does not overlap the image.
void sampleInBox(const cv::Mat& image, PixelOrder order, const cv::Rect& box, ColorSamples* samples);

/// Fits every colour of `model` to `samples` (one per colour). Throws ConfigError naming the colour when it
/// has too few pixels, or when two colours' hues overlap so that no window separates them.
ColorCalibration fitColors(const ObjectModel& model, const std::vector<ColorSamples>& samples,
                           const ColorCalibrationOptions& options = {});

/// The image scaled per channel so that its mean is grey (the grey-world assumption): finds the marker on a
/// camera whose white balance is far off. Only for finding; colours are fitted on the camera's own pixels.
cv::Mat greyWorldBalanced(const cv::Mat& bgr);

/// `model` with every hue window widened by `hue_deg` on each side and the S gate scaled by `saturation_scale`.
ObjectModel widenedColors(const ObjectModel& model, double hue_deg, double saturation_scale);

}  // namespace stereo_ga_pose
