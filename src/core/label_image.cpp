#include "stereo_ga_pose/core/label_image.h"

#include <algorithm>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

#include "label_simd.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/object_model.h"
#include "vector_clones.h"

namespace stereo_ga_pose
{
namespace
{
// Label images are made several times a frame (classification, the opening, each pyramid level) at a few sizes.
// Fresh buffers of that size come from mmap and fault in page by page on first write; on a virtual machine that
// cost more than the classification itself. This allocator keeps freed buffers by size and hands them out again.
class LabelBufferPool : public cv::MatAllocator
{
 public:
  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data0, std::size_t* step, cv::AccessFlag,
                         cv::UMatUsageFlags) const override
  {
    std::size_t total = CV_ELEM_SIZE(type);
    for (int i = dims - 1; i >= 0; --i)
    {
      if (step)
      {
        if (data0 && step[i] != cv::Mat::AUTO_STEP)
        {
          total = std::max(total, step[i]);
        }
        else
        {
          step[i] = total;
        }
      }
      total *= static_cast<std::size_t>(sizes[i]);
    }
    auto* u = new cv::UMatData(this);
    u->size = total;
    if (data0)
    {
      u->data = u->origdata = static_cast<uchar*>(data0);
      u->flags |= cv::UMatData::USER_ALLOCATED;
      return u;
    }
    uchar* data = nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = free_.find(total);
      if (it != free_.end() && !it->second.empty())
      {
        data = it->second.back();
        it->second.pop_back();
        --held_;
      }
    }
    u->data = u->origdata = data ? data : static_cast<uchar*>(cv::fastMalloc(total));
    return u;
  }
  bool allocate(cv::UMatData* u, cv::AccessFlag, cv::UMatUsageFlags) const override { return u != nullptr; }
  void deallocate(cv::UMatData* u) const override
  {
    if (!u)
    {
      return;
    }
    if (!(u->flags & cv::UMatData::USER_ALLOCATED) && u->origdata)
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (held_ < kMaxHeld)
      {
        free_[u->size].push_back(u->origdata);
        ++held_;
      }
      else
      {
        cv::fastFree(u->origdata);
      }
    }
    delete u;
  }

 private:
  static constexpr std::size_t kMaxHeld = 64;  // a few frames' worth of several estimators; the rest is freed
  mutable std::mutex mutex_;
  mutable std::unordered_map<std::size_t, std::vector<uchar*>> free_;
  mutable std::size_t held_ = 0;
};

// Never destroyed: a label image may outlive every static object.
cv::MatAllocator* labelBuffers()
{
  static cv::MatAllocator* pool = new LabelBufferPool();
  return pool;
}

}  // namespace

LabelImage pooledLabels(int rows, int cols)
{
  LabelImage out;
  out.bits.allocator = labelBuffers();
  out.bits.create(rows, cols, CV_8UC1);
  return out;
}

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

namespace
{
void checkImage(const cv::Mat& image, PixelOrder order, const std::string& what)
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
}
}  // namespace

LabelImage classify(const cv::Mat& image, PixelOrder order, const std::vector<ColorClass>& colors,
                    const std::string& what)
{
  checkImage(image, order, what);
  const bool four = order == PixelOrder::BGRA || order == PixelOrder::RGBA;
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

struct LabelClassifier::SimdGates : label_simd::ColourGates
{
};

LabelClassifier::LabelClassifier(const std::vector<ColorClass>& colors, SimdLevel simd)
    : hue_bits_(3 * 256 * 511, 0), sv_bits_(256 * 256, 0)
{
  if (colors.size() > static_cast<std::size_t>(kMaxColors))
  {
    throw InputError("at most 8 colour classes fit a label image");
  }
  // One representative colour per table cell, scored by the reference functions themselves.
  for (int ch = 0; ch < 3; ++ch)
  {
    for (int d = 1; d < 256; ++d)
    {
      const int mn = 255 - d;
      for (int num = -d; num <= d; ++num)
      {
        int c[3];  // r, g, b
        const int hi = num >= 0 ? mn + num : mn, lo = num >= 0 ? mn : mn - num;
        if (ch == 0)
        {
          c[0] = 255, c[1] = hi, c[2] = lo;  // num = g - b
        }
        else if (ch == 1)
        {
          c[1] = 255, c[2] = hi, c[0] = lo;  // num = b - r
        }
        else
        {
          c[2] = 255, c[0] = hi, c[1] = lo;  // num = r - g
        }
        const Hsv hsv = hsvFromRgb(static_cast<std::uint8_t>(c[0]), static_cast<std::uint8_t>(c[1]),
                                   static_cast<std::uint8_t>(c[2]));
        std::uint8_t bits = 0;
        for (std::size_t k = 0; k < colors.size(); ++k)
        {
          if (hsv.hue_defined && hueInWindow(hsv.h, colors[k].hue_lo_deg, colors[k].hue_hi_deg))
          {
            bits |= static_cast<std::uint8_t>(1u << k);
          }
        }
        hue_bits_[(ch * 256 + d) * 511 + num + 255] = bits;
      }
    }
  }
  for (int mx = 1; mx < 256; ++mx)
  {
    for (int d = 1; d <= mx; ++d)
    {
      const Hsv hsv = hsvFromRgb(static_cast<std::uint8_t>(mx), static_cast<std::uint8_t>(mx - d),
                                 static_cast<std::uint8_t>(mx - d));
      std::uint8_t bits = 0;
      for (std::size_t k = 0; k < colors.size(); ++k)
      {
        if (hsv.s >= colors[k].min_saturation && hsv.v >= colors[k].min_value)
        {
          bits |= static_cast<std::uint8_t>(1u << k);
        }
      }
      sv_bits_[mx * 256 + d] = bits;
    }
  }
  level_ = usableSimdLevel(simd);
  if (level_ != SimdLevel::kScalar)
  {
    auto g = std::make_shared<SimdGates>();
    g->n = static_cast<int>(colors.size());
    for (std::size_t k = 0; k < colors.size(); ++k)
    {
      g->lo[k] = colors[k].hue_lo_deg;
      g->hi[k] = colors[k].hue_hi_deg;
      g->wraps[k] = colors[k].hue_lo_deg > colors[k].hue_hi_deg;  // hueInWindow's own case split
      int t = 256;  // V = max / 255 grows with max: the gate is a threshold, found with the reference formula
      for (int mx = 255; mx >= 0; --mx)
      {
        if (hsvFromRgb(static_cast<std::uint8_t>(mx), 0, 0).v >= colors[k].min_value)
        {
          t = mx;
        }
        else
        {
          break;
        }
      }
      // Colours sharing a saturation / value gate (the default model's four do) test it once per pixel.
      int gi = 0;
      while (gi < g->n_gates && !(g->min_s[gi] == colors[k].min_saturation && g->min_max[gi] == t))
      {
        ++gi;
      }
      if (gi == g->n_gates)
      {
        g->min_s[gi] = colors[k].min_saturation;
        g->min_max[gi] = t;
        ++g->n_gates;
      }
      g->gate[k] = gi;
    }
    label_simd::setHueRanges(g.get());
    gates_ = g;
  }
}

LabelImage LabelClassifier::classify(const cv::Mat& image, PixelOrder order, const std::string& what) const
{
  return classify(image, order, cv::Rect(0, 0, image.cols, image.rows), what);
}

LabelImage LabelClassifier::classify(const cv::Mat& image, PixelOrder order, const cv::Rect& region,
                                     const std::string& what) const
{
  return classify(image, order, std::vector<cv::Rect>{region}, what);
}

LabelView::LabelView(const std::vector<int>& bits)
{
  bool consecutive = true;
  for (std::size_t c = 0; c < bits.size(); ++c)
  {
    consecutive = consecutive && bits[c] == bits[0] + static_cast<int>(c);
  }
  as_is_ = consecutive && !bits.empty() && bits[0] == 0;
  shift_ = consecutive && !bits.empty() ? bits[0] : -1;
  mask_ = static_cast<std::uint8_t>((1u << bits.size()) - 1u);
  for (int v = 0; v < 256; ++v)
  {
    int out = 0;
    for (std::size_t c = 0; c < bits.size(); ++c)
    {
      out |= ((v >> bits[c]) & 1) << c;
    }
    lut_[v] = static_cast<std::uint8_t>(out);
  }
}

void LabelView::apply(const std::uint8_t* __restrict src, std::uint8_t* __restrict dst, int n) const
{
  // Locals: a byte store may alias any field, which would stop the vectoriser.
  const int shift = shift_;
  const std::uint8_t mask = mask_;
  if (shift >= 0)
  {
    for (int x = 0; x < n; ++x)
    {
      dst[x] = static_cast<std::uint8_t>((src[x] >> shift) & mask);
    }
    return;
  }
  const std::uint8_t* lut = lut_;
  for (int x = 0; x < n; ++x)
  {
    dst[x] = lut[src[x]];
  }
}

LabelImage LabelClassifier::classify(const cv::Mat& image, PixelOrder order, const std::vector<cv::Rect>& regions,
                                     const std::string& what) const
{
  return classify(image, order, regions, what, {}, nullptr);
}

LabelImage LabelClassifier::classify(const cv::Mat& image, PixelOrder order, const std::vector<cv::Rect>& regions,
                                     const std::string& what, const std::vector<const LabelView*>& views,
                                     std::vector<LabelImage>* view_images) const
{
  checkImage(image, order, what);
  const cv::Rect full(0, 0, image.cols, image.rows);
  std::vector<cv::Rect> rois;
  for (const cv::Rect& r : regions)
  {
    const cv::Rect c = r & full;
    if (c == full)
    {
      rois.assign(1, full);  // the whole image: no other region adds a pixel, and nothing needs zeroing
      break;
    }
    if (c.area() > 0 && std::none_of(rois.begin(), rois.end(), [&](const cv::Rect& k) { return (k & c) == c; }))
    {
      rois.push_back(c);  // not inside one already there
    }
  }
  const bool four = order == PixelOrder::BGRA || order == PixelOrder::RGBA;
  const bool rgb_first = order == PixelOrder::RGB || order == PixelOrder::RGBA;
  const int step = four ? 4 : 3;
  const int ri = rgb_first ? 0 : 2, bi = rgb_first ? 2 : 0;
  LabelImage out = pooledLabels(image.rows, image.cols);
  const bool partial = rois.size() != 1 || rois[0] != full;
  if (partial)
  {
    out.bits.setTo(0);
  }
  if (view_images)
  {
    view_images->clear();
    for (std::size_t v = 0; v < views.size(); ++v)
    {
      view_images->push_back(pooledLabels(image.rows, image.cols));
      if (partial)
      {
        view_images->back().bits.setTo(0);
      }
    }
  }
  const auto run = [&](int y, int x0, int x1)
  {
    const std::uint8_t* px = image.ptr<std::uint8_t>(y) + x0 * step;
    std::uint8_t* dst = out.bits.ptr<std::uint8_t>(y);
    int x = x0;
    if (gates_)
    {
      const int n = x1 - x0;
      const int done =
          level_ == SimdLevel::kAvx512 ? label_simd::classifyRowAvx512(px, n, step, rgb_first, *gates_, dst + x0)
          : level_ == SimdLevel::kNeon ? label_simd::classifyRowNeon(px, n, step, rgb_first, *gates_, dst + x0)
                                       : label_simd::classifyRowAvx2(px, n, step, rgb_first, *gates_, dst + x0);
      x += done;
      px += done * step;
    }
    for (; x < x1; ++x, px += step)
    {
      dst[x] = bitsOf(px[ri], px[1], px[bi]);
    }
    for (std::size_t v = 0; view_images && v < views.size(); ++v)
    {
      views[v]->apply(dst + x0, (*view_images)[v].bits.ptr<std::uint8_t>(y) + x0, x1 - x0);
    }
  };
  forEachRegionRun(rois, image.rows, run);  // each pixel once
  return out;
}

namespace
{
// dst[i] = a[i] | b[i]: the one operation of the dilation, in vector loops (SGP_VECTOR_CLONES).
SGP_VECTOR_CLONES void orBytes(std::uint8_t* dst, const std::uint8_t* a, const std::uint8_t* b, std::size_t n)
{
  for (std::size_t i = 0; i < n; ++i)
  {
    dst[i] = static_cast<std::uint8_t>(a[i] | b[i]);
  }
}

// OR over windows of `window` elements: out[i] = in[i] | in[i + unit] | ... | in[i + (window - 1) unit], for
// every i whose window lies inside the n bytes (the callers pad so that all the windows they read do).
// Doubling: P_2s[i] = P_s[i] | P_s[i + s unit], and the window is the P_s of the binary digits of `window`
// laid end to end, so a radius-12 window costs 8 passes instead of 24.
void windowOr(std::vector<std::uint8_t>& in, std::size_t unit, int window, std::vector<std::uint8_t>& tmp,
              std::vector<std::uint8_t>& out)
{
  const std::size_t n = in.size();
  tmp.resize(n);
  out.assign(n, 0);
  std::size_t offset = 0;
  for (std::size_t s = 1; s <= static_cast<std::size_t>(window); s <<= 1)
  {
    if (window & s)
    {
      const std::size_t shift = offset * unit;
      if (shift < n)
      {
        orBytes(out.data(), out.data(), in.data() + shift, n - shift);
      }
      offset += s;
    }
    if (2 * s <= static_cast<std::size_t>(window))
    {
      const std::size_t shift = s * unit;
      if (shift < n)
      {
        orBytes(tmp.data(), in.data(), in.data() + shift, n - shift);
        std::copy(in.end() - static_cast<std::ptrdiff_t>(shift), in.end(),
                  tmp.end() - static_cast<std::ptrdiff_t>(shift));
      }
      in.swap(tmp);
    }
  }
}
}  // namespace

LabelImage erodeLabels3(const LabelImage& labels)
{
  // AND over the 3x3 neighbourhood, bit by bit: rows, then columns; the border repeats the edge pixels.
  const int w = labels.bits.cols, h = labels.bits.rows;
  LabelImage out = pooledLabels(h, w);
  if (w < 2 || h < 2)
  {
    labels.bits.copyTo(out.bits);
    return out;
  }
  thread_local std::vector<std::uint8_t> rows;
  rows.resize(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
  {
    const std::uint8_t* p = labels.bits.ptr<std::uint8_t>(y);
    std::uint8_t* t = rows.data() + static_cast<std::size_t>(y) * w;
    t[0] = p[0] & p[1];
    for (int x = 1; x + 1 < w; ++x)
    {
      t[x] = p[x - 1] & p[x] & p[x + 1];
    }
    t[w - 1] = p[w - 2] & p[w - 1];
  }
  for (int y = 0; y < h; ++y)
  {
    const std::uint8_t* a = rows.data() + static_cast<std::size_t>(std::max(0, y - 1)) * w;
    const std::uint8_t* b = rows.data() + static_cast<std::size_t>(y) * w;
    const std::uint8_t* c = rows.data() + static_cast<std::size_t>(std::min(h - 1, y + 1)) * w;
    std::uint8_t* o = out.bits.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x)
    {
      o[x] = a[x] & b[x] & c[x];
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
  // A square OR window grows every colour bit at once and is separable: rows, then columns. Outside the
  // image counts as 0, as OpenCV's dilation border does; the result equals dilating colour by colour (tested).
  const int w = labels.bits.cols, h = labels.bits.rows, r = radius_px, window = 2 * r + 1;
  const std::uint8_t keep = static_cast<std::uint8_t>(num_colors >= 8 ? 0xFF : (1u << num_colors) - 1);
  thread_local std::vector<std::uint8_t> a, b, c;
  // Rows, each padded with r zeros on both sides, as one long array: a window starting at padded column x
  // covers columns x - r .. x + r and never leaves its row's padding.
  const std::size_t pw = static_cast<std::size_t>(w + 2 * r);
  a.assign(pw * h, 0);
  for (int y = 0; y < h; ++y)
  {
    const std::uint8_t* src = labels.bits.ptr<std::uint8_t>(y);
    std::uint8_t* dst = a.data() + y * pw + r;
    for (int x = 0; x < w; ++x)
    {
      dst[x] = src[x] & keep;
    }
  }
  windowOr(a, 1, window, b, c);
  // Columns: r zero rows above and below, windows of rows.
  a.assign(static_cast<std::size_t>(w) * (h + 2 * r), 0);
  for (int y = 0; y < h; ++y)
  {
    std::copy(c.data() + y * pw, c.data() + y * pw + w, a.data() + static_cast<std::size_t>(y + r) * w);
  }
  windowOr(a, static_cast<std::size_t>(w), window, b, c);
  LabelImage out = pooledLabels(h, w);
  for (int y = 0; y < h; ++y)
  {
    std::copy(c.data() + static_cast<std::size_t>(y) * w, c.data() + static_cast<std::size_t>(y + 1) * w,
              out.bits.ptr<std::uint8_t>(y));
  }
  return out;
}

}  // namespace stereo_ga_pose
