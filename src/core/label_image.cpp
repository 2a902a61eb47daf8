#include "stereo_ga_pose/core/label_image.h"

#include <opencv2/imgproc.hpp>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/object_model.h"

namespace stereo_ga_pose
{
PixelOrder pixelOrderFromEncoding(const std::string& encoding)
{
  if (encoding == "bgr8")
  {
    return PixelOrder::BGR;
  }
  if (encoding == "rgb8")
  {
    return PixelOrder::RGB;
  }
  if (encoding == "bgra8")
  {
    return PixelOrder::BGRA;
  }
  if (encoding == "rgba8")
  {
    return PixelOrder::RGBA;
  }
  throw InputError("image encoding '" + encoding +
                   "' is not supported: expected bgr8, rgb8, bgra8 or rgba8 (the hue test needs colour)");
}

LabelImage classify(const cv::Mat& image, PixelOrder order, const std::vector<ColorClass>& colors,
                    const std::string& what)
{
  if (image.empty())
  {
    throw InputError(what + " is empty");
  }
  const bool four = order == PixelOrder::BGRA || order == PixelOrder::RGBA;
  const int expected = four ? CV_8UC4 : CV_8UC3;
  if (image.type() != expected)
  {
    throw InputError(what + " must be 8-bit with " + std::to_string(four ? 4 : 3) +
                     " channels for its pixel order, got " + std::to_string(image.channels()) +
                     " channel(s) of depth code " + std::to_string(image.depth()));
  }
  if (colors.size() > static_cast<std::size_t>(kMaxColors))
  {
    throw InputError("at most 8 colour classes fit a label image");
  }
  const bool rgb_first = order == PixelOrder::RGB || order == PixelOrder::RGBA;
  const int step = four ? 4 : 3;
  LabelImage out;
  out.bits.create(image.rows, image.cols, CV_8UC1);
  for (int y = 0; y < image.rows; ++y)
  {
    const std::uint8_t* px = image.ptr<std::uint8_t>(y);
    std::uint8_t* dst = out.bits.ptr<std::uint8_t>(y);
    for (int x = 0; x < image.cols; ++x, px += step)
    {
      const std::uint8_t r = rgb_first ? px[0] : px[2];
      const std::uint8_t g = px[1];
      const std::uint8_t b = rgb_first ? px[2] : px[0];
      const Hsv hsv = hsvFromRgb(r, g, b);
      std::uint8_t bits = 0;
      for (std::size_t c = 0; c < colors.size(); ++c)
      {
        if (colors[c].matches(hsv))
        {
          bits |= static_cast<std::uint8_t>(1u << c);
        }
      }
      dst[x] = bits;
    }
  }
  return out;
}

LabelImage dilateLabels(const LabelImage& labels, int radius_px, int num_colors)
{
  if (radius_px <= 0)
  {
    return labels;
  }
  LabelImage out;
  out.bits = cv::Mat::zeros(labels.bits.size(), CV_8UC1);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius_px + 1, 2 * radius_px + 1));
  cv::Mat mask, grown;
  for (int c = 0; c < num_colors; ++c)
  {
    const int bit = 1 << c;
    cv::bitwise_and(labels.bits, cv::Scalar(bit), mask);
    cv::dilate(mask, grown, kernel);
    cv::bitwise_or(out.bits, grown, out.bits);
  }
  return out;
}

}  // namespace stereo_ga_pose
