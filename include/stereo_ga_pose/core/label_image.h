// Per-frame classification: each image is turned once into a label image holding one bit per model
// colour, so the fitness (evaluated thousands of times per frame) only reads bytes.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "stereo_ga_pose/core/color.h"
#include "stereo_ga_pose/core/simd_level.h"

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

/// Calls f(y, x0, x1) for every row y in [0, rows) and every run [x0, x1) of pixels inside any of `regions`, the
/// regions' pieces of a row merged so that each pixel is in one run.
template <typename F>
void forEachRegionRun(const std::vector<cv::Rect>& regions, int rows, F f)
{
  std::vector<std::pair<int, int>> spans;
  for (int y = 0; y < rows; ++y)
  {
    spans.clear();
    for (const cv::Rect& r : regions)
    {
      if (y >= r.y && y < r.y + r.height && r.width > 0)
      {
        spans.emplace_back(r.x, r.x + r.width);
      }
    }
    std::sort(spans.begin(), spans.end());
    for (std::size_t k = 0; k < spans.size();)
    {
      int x0 = spans[k].first, x1 = spans[k].second;
      for (++k; k < spans.size() && spans[k].first <= x1; ++k)
      {
        x1 = std::max(x1, spans[k].second);
      }
      f(y, x0, x1);
    }
  }
}

/// One reader's view of a label image classified with more colours than it has: its colours' bits moved to bits 0,
/// 1, ... (a shift and a mask where they are consecutive, else a table); the other bits are dropped.
class LabelView
{
 public:
  /// `bits[c]`: the shared bit of the reader's colour c.
  explicit LabelView(const std::vector<int>& bits);
  /// The reader's colours are the shared image's first bits, in order: the shared image serves it as it is
  /// (every reader tests its own colours' bits only).
  bool asIs() const { return as_is_; }
  /// dst[x] = the view of src[x], for x in [0, n).
  void apply(const std::uint8_t* src, std::uint8_t* dst, int n) const;

 private:
  bool as_is_ = false;
  int shift_ = -1;  // >= 0: consecutive bits from this one
  std::uint8_t mask_ = 0;
  std::uint8_t lut_[256] = {};
};

/// A rows x cols label image from a pool of buffers (contents undefined): a frame's label images reuse the memory
/// of earlier frames' instead of faulting fresh pages in.
LabelImage pooledLabels(int rows, int cols);

/// The plainly correct reference: HSV per pixel, every class tested. `image` is CV_8UC3 or CV_8UC4 in
/// `order`; throws InputError (naming `what`) for an empty image or a wrong type.
LabelImage classify(const cv::Mat& image, PixelOrder order, const std::vector<ColorClass>& colors,
                    const std::string& what = "image");

/// The fast classifier. On CPUs with AVX-512 or AVX2 it runs the reference's float HSV arithmetic on 16 or 8
/// pixels at a time (value gates as integer thresholds; with one shared saturation/value gate, hue windows as
/// ranges of the hue's bit patterns); otherwise, and for the last pixels of a row, the HSV test
/// factored into two tables built from the reference functions (hue bits by max channel, max - min and the
/// hue numerator; S/V bits by max and max - min). Either way its labels equal the reference's for every one
/// of the 2^24 colours (a test checks all of them, on both paths).
class LabelClassifier
{
 public:
  /// `simd`: the widest kernel to use (kScalar: the tables only, for tests and comparison).
  explicit LabelClassifier(const std::vector<ColorClass>& colors, SimdLevel simd = SimdLevel::kBest);
  /// The kernel in use (never kBest).
  SimdLevel simdLevel() const { return level_; }
  LabelImage classify(const cv::Mat& image, PixelOrder order, const std::string& what = "image") const;
  /// Classifies only the pixels inside `roi` (clipped to the image); the rest of the label image is 0.
  LabelImage classify(const cv::Mat& image, PixelOrder order, const cv::Rect& roi, const std::string& what) const;
  /// Classifies the pixels inside any of `regions` (each clipped to the image), each pixel once; the rest is 0.
  LabelImage classify(const cv::Mat& image, PixelOrder order, const std::vector<cv::Rect>& regions,
                      const std::string& what) const;
  /// The same, and `view_images` gets one label image per view, each pixel's view written right after the pixel is
  /// classified (its row still in cache): cheaper than a pass over the finished image per view.
  LabelImage classify(const cv::Mat& image, PixelOrder order, const std::vector<cv::Rect>& regions,
                      const std::string& what, const std::vector<const LabelView*>& views,
                      std::vector<LabelImage>* view_images) const;
  std::uint8_t bitsOf(std::uint8_t r, std::uint8_t g, std::uint8_t b) const
  {
    const int mx = std::max(r, std::max(g, b));
    const int d = mx - std::min(r, std::min(g, b));
    const int ch = mx == r ? 0 : (mx == g ? 1 : 2);
    const int num = ch == 0 ? g - b : (ch == 1 ? b - r : r - g);
    return static_cast<std::uint8_t>(hue_bits_[(ch * 256 + d) * 511 + num + 255] & sv_bits_[mx * 256 + d]);
  }

 private:
  std::vector<std::uint8_t> hue_bits_;  // [3][256][511]
  std::vector<std::uint8_t> sv_bits_;   // [256][256]
  struct SimdGates;
  std::shared_ptr<const SimdGates> gates_;  // null: tables only
  SimdLevel level_ = SimdLevel::kScalar;
};

/// Each colour bit grown by `radius_px` (square neighbourhood), colour by colour. The coarse levels of the
/// search use it: a sphere projected near, not on, its blob already scores, which widens the basin.
LabelImage dilateLabels(const LabelImage& labels, int radius_px, int num_colors);

/// Each colour bit kept only where its whole 3x3 neighbourhood has it (the image's edge pixels repeated): with a
/// dilation by one more pixel, an opening that removes isolated pixels (sensor noise in dim light) before the
/// coarse levels grow them into blobs.
LabelImage erodeLabels3(const LabelImage& labels);

}  // namespace stereo_ga_pose
