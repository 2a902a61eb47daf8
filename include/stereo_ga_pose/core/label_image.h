// Per-frame classification: each image is turned once into a label image holding one bit per model
// colour, so the fitness (evaluated thousands of times per frame) only reads bytes.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/color.h"

namespace stereo_ga_pose
{
enum class PixelOrder
{
  BGR,
  RGB,
  BGRA,
  RGBA
};

/// Parses "bgr8", "rgb8", "bgra8", "rgba8" (the ROS encodings); throws InputError naming the encoding.
PixelOrder pixelOrderFromEncoding(const std::string& encoding);

/// CV_8UC1; bit c of a pixel is set when the pixel matches colour class c.
struct LabelImage
{
  cv::Mat bits;
  int width() const { return bits.cols; }
  int height() const { return bits.rows; }
};

/// The plainly correct reference: HSV per pixel, every class tested. `image` is CV_8UC3 or CV_8UC4 in
/// `order`; throws InputError (naming `what`) for an empty image or a wrong type.
LabelImage classify(const cv::Mat& image, PixelOrder order, const std::vector<ColorClass>& colors,
                    const std::string& what = "image");

/// Each colour bit grown by `radius_px` (square neighbourhood), colour by colour. The coarse levels of the
/// search use it: a sphere projected near, not on, its blob already scores, which widens the basin.
LabelImage dilateLabels(const LabelImage& labels, int radius_px, int num_colors);

}  // namespace stereo_ga_pose
