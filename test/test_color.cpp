#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "stereo_ga_pose/core/color.h"
#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/search_strategy.h"
#include "test_util.h"

using namespace stereo_ga_pose;

TEST(Hsv, PrimariesAndSecondaries)
{
  const Hsv red = hsvFromRgb(255, 0, 0);
  EXPECT_TRUE(red.hue_defined);
  EXPECT_FLOAT_EQ(red.h, 0.0f);
  EXPECT_FLOAT_EQ(red.s, 1.0f);
  EXPECT_FLOAT_EQ(red.v, 1.0f);
  EXPECT_FLOAT_EQ(hsvFromRgb(0, 255, 0).h, 120.0f);
  EXPECT_FLOAT_EQ(hsvFromRgb(0, 0, 255).h, 240.0f);
  EXPECT_FLOAT_EQ(hsvFromRgb(255, 255, 0).h, 60.0f);
  EXPECT_FLOAT_EQ(hsvFromRgb(0, 255, 255).h, 180.0f);
  EXPECT_FLOAT_EQ(hsvFromRgb(255, 0, 255).h, 300.0f);
  // Red with a little blue wraps below 360, not to a negative hue.
  EXPECT_NEAR(hsvFromRgb(255, 0, 51).h, 348.0f, 1e-4);
  const Hsv mid = hsvFromRgb(100, 50, 0);
  EXPECT_NEAR(mid.h, 30.0f, 1e-4);
  EXPECT_NEAR(mid.s, 1.0f, 1e-6);
  EXPECT_NEAR(mid.v, 100.0f / 255.0f, 1e-6);
  EXPECT_NEAR(hsvFromRgb(200, 100, 100).s, 0.5f, 1e-6);
}

TEST(Hsv, GreyAndBlackHaveNoHue)
{
  EXPECT_FALSE(hsvFromRgb(128, 128, 128).hue_defined);
  EXPECT_FLOAT_EQ(hsvFromRgb(128, 128, 128).s, 0.0f);
  EXPECT_FALSE(hsvFromRgb(0, 0, 0).hue_defined);
  EXPECT_FLOAT_EQ(hsvFromRgb(0, 0, 0).v, 0.0f);
}

TEST(HueWindow, PlainIsInclusive)
{
  EXPECT_TRUE(hueInWindow(90.0f, 90.0f, 150.0f));
  EXPECT_TRUE(hueInWindow(150.0f, 90.0f, 150.0f));
  EXPECT_TRUE(hueInWindow(120.0f, 90.0f, 150.0f));
  EXPECT_FALSE(hueInWindow(89.9f, 90.0f, 150.0f));
  EXPECT_FALSE(hueInWindow(150.1f, 90.0f, 150.0f));
}

TEST(HueWindow, WrapsThroughZero)
{
  EXPECT_TRUE(hueInWindow(350.0f, 340.0f, 20.0f));
  EXPECT_TRUE(hueInWindow(0.0f, 340.0f, 20.0f));
  EXPECT_TRUE(hueInWindow(20.0f, 340.0f, 20.0f));
  EXPECT_TRUE(hueInWindow(340.0f, 340.0f, 20.0f));
  EXPECT_FALSE(hueInWindow(21.0f, 340.0f, 20.0f));
  EXPECT_FALSE(hueInWindow(339.0f, 340.0f, 20.0f));
  EXPECT_FALSE(hueInWindow(180.0f, 340.0f, 20.0f));
}

TEST(ColorClass, HueCentreOfPlainAndWrappingWindows)
{
  EXPECT_DOUBLE_EQ((ColorClass{"g", 90.0f, 150.0f, 0, 0}).hueCentreDeg(), 120.0);
  EXPECT_DOUBLE_EQ((ColorClass{"r", 340.0f, 20.0f, 0, 0}).hueCentreDeg(), 0.0);
  EXPECT_DOUBLE_EQ((ColorClass{"m", 300.0f, 40.0f, 0, 0}).hueCentreDeg(), 350.0);
  EXPECT_DOUBLE_EQ((ColorClass{"o", 350.0f, 30.0f, 0, 0}).hueCentreDeg(), 10.0);
}

TEST(ColorClass, SaturationAndValueGates)
{
  ColorClass red{"red", 340.0f, 20.0f, 0.35f, 0.15f};
  EXPECT_TRUE(red.matchesRgb(200, 20, 20));
  EXPECT_FALSE(red.matchesRgb(200, 150, 150));  // S = 0.25 < 0.35
  EXPECT_FALSE(red.matchesRgb(30, 0, 0));       // V = 0.118 < 0.15
  EXPECT_TRUE(red.matchesRgb(39, 0, 0));        // V = 0.153
  EXPECT_FALSE(red.matchesRgb(20, 200, 20));    // green hue
  ColorClass any{"any", 0.0f, 360.0f, 0.0f, 0.0f};
  EXPECT_FALSE(any.matchesRgb(90, 90, 90)) << "grey has no hue and matches no window";
  EXPECT_TRUE(any.matchesRgb(90, 91, 90));
}

TEST(Classify, BitsPerColourAndPixelOrders)
{
  const ObjectModel m = defaultModel();  // red, green, blue, yellow in file order
  cv::Mat bgr(1, 5, CV_8UC3);
  bgr.at<cv::Vec3b>(0, 0) = {20, 20, 220};   // red
  bgr.at<cv::Vec3b>(0, 1) = {20, 220, 20};   // green
  bgr.at<cv::Vec3b>(0, 2) = {220, 60, 20};   // blue (h = 228)
  bgr.at<cv::Vec3b>(0, 3) = {20, 220, 220};  // yellow (h = 60)
  bgr.at<cv::Vec3b>(0, 4) = {128, 128, 128};
  const LabelImage l = classify(bgr, PixelOrder::BGR, m.colors);
  ASSERT_EQ(m.colors[0].name, "red");
  EXPECT_EQ(l.bits.at<std::uint8_t>(0, 0), 1);
  EXPECT_EQ(l.bits.at<std::uint8_t>(0, 1), 2);
  EXPECT_EQ(l.bits.at<std::uint8_t>(0, 2), 4);
  EXPECT_EQ(l.bits.at<std::uint8_t>(0, 3), 8);
  EXPECT_EQ(l.bits.at<std::uint8_t>(0, 4), 0);
  cv::Mat rgba(1, 1, CV_8UC4, cv::Scalar(220, 20, 20, 255));  // red in RGBA
  EXPECT_EQ(classify(rgba, PixelOrder::RGBA, m.colors).bits.at<std::uint8_t>(0, 0), 1);
  EXPECT_EQ(classify(rgba, PixelOrder::BGRA, m.colors).bits.at<std::uint8_t>(0, 0), 4);  // read as blue
}

TEST(Classify, RejectsBadImages)
{
  const ObjectModel m = defaultModel();
  expectError<InputError>([&] { classify(cv::Mat(), PixelOrder::BGR, m.colors, "left image"); },
                          {"left image", "empty"});
  expectError<InputError>([&] { classify(cv::Mat(4, 4, CV_8UC1), PixelOrder::BGR, m.colors, "left image"); },
                          {"left image", "3 channels"});
  expectError<InputError>([] { pixelOrderFromEncoding("mono8"); }, {"mono8", "bgr8"});
  EXPECT_EQ(pixelOrderFromEncoding("rgba8"), PixelOrder::RGBA);
}

namespace
{
// Each kernel's labels of `all` (every colour once, pixel i = colour i) against the reference's bits for `colors`.
void expectEveryKernelMatches(const std::vector<ColorClass>& colors, const cv::Mat& all)
{
  cv::Mat want(4096, 4096, CV_8UC1);
  for (int i = 0; i < (1 << 24); ++i)
  {
    const Hsv hsv = hsvFromRgb(i >> 16, (i >> 8) & 255, i & 255);
    std::uint8_t bits = 0;
    for (std::size_t c = 0; c < colors.size(); ++c)
    {
      bits |= colors[c].matches(hsv) ? static_cast<std::uint8_t>(1u << c) : 0;
    }
    want.at<std::uint8_t>(i >> 12, i & 4095) = bits;
  }
  for (SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    const LabelClassifier classifier(colors, level);
    EXPECT_EQ(cv::countNonZero(classifier.classify(all, PixelOrder::BGR).bits != want), 0) << simdLevelName(level);
  }
}
}  // namespace

TEST(Classify, FastPathsEqualTheReferenceForEveryColour)
{
  const ObjectModel m = defaultModel();
  std::vector<ColorClass> colors = m.colors;
  colors.push_back({"any", 0.0f, 360.0f, 0.0f, 0.0f});       // no gates at all
  colors.push_back({"odd", 12.5f, 12.75f, 0.501f, 0.999f});  // a narrow window and tight gates
  colors.push_back({"wide", 300.0f, 299.0f, 0.05f, 0.9f});   // a window wrapping through 0 almost all round
  const LabelClassifier tables(colors, SimdLevel::kScalar), avx2(colors, SimdLevel::kAvx2),
      avx512(colors, SimdLevel::kAvx512), neon(colors, SimdLevel::kNeon);
  std::printf("[   INFO   ] kernels tested: %s, %s, %s\n", simdLevelName(avx2.simdLevel()),
              simdLevelName(avx512.simdLevel()), simdLevelName(neon.simdLevel()));
  // Every colour once: a 4096 x 4096 BGR image, and the reference's bits for each pixel.
  cv::Mat all(4096, 4096, CV_8UC3), want(4096, 4096, CV_8UC1);
  long table_mismatches = 0;
  for (int r = 0; r < 256; ++r)
  {
    for (int g = 0; g < 256; ++g)
    {
      for (int b = 0; b < 256; ++b)
      {
        const Hsv hsv = hsvFromRgb(r, g, b);
        std::uint8_t bits = 0;
        for (std::size_t c = 0; c < colors.size(); ++c)
        {
          bits |= colors[c].matches(hsv) ? static_cast<std::uint8_t>(1u << c) : 0;
        }
        table_mismatches += tables.bitsOf(r, g, b) != bits;
        const int i = (r << 16) | (g << 8) | b;
        all.at<cv::Vec3b>(i >> 12, i & 4095) = cv::Vec3b(b, g, r);
        want.at<std::uint8_t>(i >> 12, i & 4095) = bits;
      }
    }
  }
  EXPECT_EQ(table_mismatches, 0);
  EXPECT_EQ(cv::countNonZero(tables.classify(all, PixelOrder::BGR).bits != want), 0);
  EXPECT_EQ(cv::countNonZero(avx2.classify(all, PixelOrder::BGR).bits != want), 0);
  EXPECT_EQ(cv::countNonZero(avx512.classify(all, PixelOrder::BGR).bits != want), 0);
  EXPECT_EQ(cv::countNonZero(neon.classify(all, PixelOrder::BGR).bits != want), 0);
  // The default model alone (4 colours sharing one S/V gate: the kernels' specialized path); its classes are
  // the first four above, so its reference bits are the low nibble.
  cv::Mat want4;
  cv::bitwise_and(want, cv::Scalar(0x0F), want4);
  for (SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    const LabelClassifier model_only(m.colors, level);
    EXPECT_EQ(cv::countNonZero(model_only.classify(all, PixelOrder::BGR).bits != want4), 0) << simdLevelName(level);
  }
  // Two models on one classification: the default marker's and the tool marker's eight colours, one shared gate
  // (the other specialized path).
  std::vector<ColorClass> eight = m.colors;
  for (const ColorClass& c : ObjectModel::loadFile(sourcePath("config/model_tool.yaml")).colors)
  {
    eight.push_back(c);
  }
  expectEveryKernelMatches(eight, all);
  // Eight windows at the edges of the specialized kernels' integer ranges, one shared gate: bounds at 0 and 360,
  // a single hue, fractional bounds a colour calibration leaves, windows through 0 from narrow to almost all round.
  const std::vector<ColorClass> edges = {
      {"zero", 0.0f, 0.0f, 0.3f, 0.2f},          {"full", 0.0f, 360.0f, 0.3f, 0.2f},
      {"wrap_narrow", 359.9f, 0.1f, 0.3f, 0.2f}, {"wrap_wide", 300.0f, 299.0f, 0.3f, 0.2f},
      {"point", 120.0f, 120.0f, 0.3f, 0.2f},     {"frac", 37.35f, 61.8f, 0.3f, 0.2f},
      {"wrap_frac", 339.7f, 20.3f, 0.3f, 0.2f},  {"top", 350.0f, 360.0f, 0.3f, 0.2f}};
  expectEveryKernelMatches(edges, all);
}

TEST(Classify, SeveralRegionsEachPixelOnceTheRestZero)
{
  const ObjectModel m = defaultModel();
  cv::Mat img(60, 90, CV_8UC3);
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
  const LabelImage ref = classify(img, PixelOrder::BGR, m.colors);
  const std::vector<cv::Rect> regions = {{5, 5, 40, 30}, {30, 20, 50, 30}, {-10, 55, 300, 20}, {70, 0, 0, 10}};
  for (SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    const LabelImage got = LabelClassifier(m.colors, level).classify(img, PixelOrder::BGR, regions, "image");
    for (int y = 0; y < img.rows; ++y)
    {
      for (int x = 0; x < img.cols; ++x)
      {
        bool inside = false;
        for (const cv::Rect& r : regions)
        {
          inside = inside || r.contains(cv::Point(x, y));
        }
        ASSERT_EQ(got.bits.at<std::uint8_t>(y, x), inside ? ref.bits.at<std::uint8_t>(y, x) : 0)
            << simdLevelName(level) << " at " << x << ", " << y;
      }
    }
  }
}

TEST(Classify, ViewsHoldEachReadersBitsInsideTheRegionsTheRestZero)
{
  // Two models' eight colours: one view takes bits 4-7 (a shift), one bits 6, 1, 3 (a table); the view of
  // bits 0-3 is the shared image itself.
  std::vector<ColorClass> eight = defaultModel().colors;
  for (const ColorClass& c : ObjectModel::loadFile(sourcePath("config/model_tool.yaml")).colors)
  {
    eight.push_back(c);
  }
  const LabelView shifted({4, 5, 6, 7}), picked({6, 1, 3}), first({0, 1, 2, 3});
  EXPECT_FALSE(shifted.asIs());
  EXPECT_FALSE(picked.asIs());
  EXPECT_TRUE(first.asIs());
  cv::Mat img(60, 90, CV_8UC3);
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
  const LabelImage ref = classify(img, PixelOrder::BGR, eight);
  const std::vector<std::vector<cv::Rect>> region_sets = {{{0, 0, 90, 60}}, {{5, 5, 40, 30}, {30, 20, 50, 30}}};
  for (SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    for (const std::vector<cv::Rect>& regions : region_sets)
    {
      std::vector<LabelImage> views;
      const LabelImage got =
          LabelClassifier(eight, level).classify(img, PixelOrder::BGR, regions, "image", {&shifted, &picked}, &views);
      ASSERT_EQ(views.size(), 2u);
      for (int y = 0; y < img.rows; ++y)
      {
        for (int x = 0; x < img.cols; ++x)
        {
          bool inside = false;
          for (const cv::Rect& r : regions)
          {
            inside = inside || r.contains(cv::Point(x, y));
          }
          const int b = inside ? ref.bits.at<std::uint8_t>(y, x) : 0;
          ASSERT_EQ(got.bits.at<std::uint8_t>(y, x), b) << simdLevelName(level);
          ASSERT_EQ(views[0].bits.at<std::uint8_t>(y, x), b >> 4) << simdLevelName(level) << " at " << x << ", " << y;
          ASSERT_EQ(views[1].bits.at<std::uint8_t>(y, x),
                    ((b >> 6) & 1) | (((b >> 1) & 1) << 1) | (((b >> 3) & 1) << 2))
              << simdLevelName(level) << " at " << x << ", " << y;
        }
      }
    }
  }
}

TEST(Classify, FastImageEqualsReferenceImage)
{
  const ObjectModel m = defaultModel();
  for (SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    const LabelClassifier fast(m.colors, level);
    for (int width : {64, 67, 5, 16, 27})  // whole SIMD steps, tails, rows shorter than one step
    {
      cv::Mat img(48, width, CV_8UC4);
      cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
      cv::Mat bgr;
      cv::cvtColor(img, bgr, cv::COLOR_BGRA2BGR);
      for (PixelOrder o : {PixelOrder::BGRA, PixelOrder::RGBA, PixelOrder::BGR, PixelOrder::RGB})
      {
        const cv::Mat& in = o == PixelOrder::BGRA || o == PixelOrder::RGBA ? img : bgr;
        const cv::Mat ref = classify(in, o, m.colors).bits;
        EXPECT_EQ(cv::countNonZero(fast.classify(in, o).bits != ref), 0) << width;
        // A region: equal inside, zero outside.
        const cv::Rect roi(width / 5, 7, width - width / 5 - 1, 30);
        const cv::Mat part = fast.classify(in, o, roi, "image").bits;
        EXPECT_EQ(cv::countNonZero(part(roi) != ref(roi)), 0) << width;
        EXPECT_EQ(cv::countNonZero(part) - cv::countNonZero(part(roi)), 0) << width;
      }
    }
    expectError<InputError>([&] { fast.classify(cv::Mat(), PixelOrder::BGR, "right image"); },
                            {"right image", "empty"});
  }
}

// The one-pass OR dilation against OpenCV's dilation of each colour on its own (the former implementation).
TEST(Classify, DilationEqualsPerColourOpenCvDilation)
{
  cv::RNG rng(3);
  for (int radius : {1, 2, 4, 7, 12, 20})
  {
    for (cv::Size size : {cv::Size(640, 480), cv::Size(37, 23), cv::Size(5, 60)})
    {
      LabelImage l;
      l.bits.create(size, CV_8UC1);
      rng.fill(l.bits, cv::RNG::UNIFORM, 0, 256);
      cv::Mat sparse = l.bits.clone();
      cv::Mat keep;
      cv::compare(l.bits, 250, keep, cv::CMP_GT);  // sparse labels, as real frames have
      sparse.setTo(0, ~keep);
      l.bits = sparse;
      for (int colours : {4, 8})
      {
        cv::Mat want = cv::Mat::zeros(size, CV_8UC1), mask, grown;
        const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1));
        for (int c = 0; c < colours; ++c)
        {
          cv::bitwise_and(l.bits, cv::Scalar(1 << c), mask);
          cv::dilate(mask, grown, kernel);
          cv::bitwise_or(want, grown, want);
        }
        EXPECT_EQ(cv::countNonZero(dilateLabels(l, radius, colours).bits != want), 0)
            << "radius " << radius << " size " << size << " colours " << colours;
      }
    }
  }
}

TEST(Classify, DilationGrowsEachColourSeparately)
{
  LabelImage l;
  l.bits = cv::Mat::zeros(9, 9, CV_8UC1);
  l.bits.at<std::uint8_t>(4, 4) = 1;
  l.bits.at<std::uint8_t>(4, 6) = 2;
  const LabelImage d = dilateLabels(l, 1, 2);
  EXPECT_EQ(d.bits.at<std::uint8_t>(3, 3), 1);
  EXPECT_EQ(d.bits.at<std::uint8_t>(4, 5), 3);  // both colours reach the pixel between them
  EXPECT_EQ(d.bits.at<std::uint8_t>(5, 7), 2);
  EXPECT_EQ(d.bits.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(cv::countNonZero(d.bits), 9 + 9 - 3);
}

// The opening of the coarse levels: erodeLabels3 equals OpenCV's 3x3 erosion colour by colour (edge pixels
// repeated), and removes a lone noise pixel while a ball-sized blob survives.
TEST(Classify, ErosionKeepsOnlyWholeNeighbourhoods)
{
  cv::RNG rng(9);
  for (cv::Size size : {cv::Size(640, 480), cv::Size(37, 23), cv::Size(2, 9)})
  {
    LabelImage l;
    l.bits.create(size, CV_8UC1);
    rng.fill(l.bits, cv::RNG::UNIFORM, 0, 256);
    cv::Mat want = cv::Mat::zeros(size, CV_8UC1), mask, eroded;
    for (int c = 0; c < 8; ++c)
    {
      cv::bitwise_and(l.bits, cv::Scalar(1 << c), mask);
      cv::erode(mask, eroded, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
      cv::bitwise_or(want, eroded, want);
    }
    EXPECT_EQ(cv::countNonZero(erodeLabels3(l).bits != want), 0) << size;
  }
  LabelImage l;
  l.bits = cv::Mat::zeros(40, 40, CV_8UC1);
  l.bits.at<std::uint8_t>(5, 5) = 1;                            // noise
  cv::circle(l.bits, cv::Point(25, 25), 5, cv::Scalar(2), -1);  // a small ball
  const LabelImage e = erodeLabels3(l);
  EXPECT_EQ(e.bits.at<std::uint8_t>(5, 5), 0);
  EXPECT_EQ(e.bits.at<std::uint8_t>(25, 25), 2);
  EXPECT_EQ(dilateLabels(e, 1, 2).bits.at<std::uint8_t>(25, 29), 2) << "the opening gives the blob back";
}

// The cold search's levels against the frame's budget, on a clock that advances 1 ms per reading: each step (the
// opening, then a level) "costs" 1 ms, and no level begins that the longest step so far says would end past the
// budget. Then no levels at all come back, so that the GA does not start on half a pyramid.
TEST(Classify, ThePyramidBeginsNoLevelThatWouldEndPastTheBudget)
{
  LabelImage l;
  l.bits = cv::Mat::zeros(60, 80, CV_8UC1);
  cv::circle(l.bits, cv::Point(30, 30), 6, cv::Scalar(1), -1);
  cv::circle(l.bits, cv::Point(50, 30), 6, cv::Scalar(4), -1);
  LabelIds ids;
  const StereoLabels exact(l, l, ids.next());
  const std::vector<int> dilation = {12, 4, 0};
  const std::vector<StereoLabels> whole = buildLabelPyramid(exact, dilation, 3, ids);
  ASSERT_EQ(whole.size(), 3u);
  double now = 0.0;
  const auto clock = [&now] { return (now += 1.0) - 1.0; };
  // Readings at 0 (start), 1 (opened), 2 (first level), 3 (second level): a budget of 3 holds the whole pyramid.
  const std::vector<StereoLabels> held = buildLabelPyramid(exact, dilation, 3, ids, {clock, 3.0});
  ASSERT_EQ(held.size(), whole.size());
  for (std::size_t k = 0; k < whole.size(); ++k)
  {
    EXPECT_EQ(cv::countNonZero(held[k].left.bits != whole[k].left.bits), 0) << "level " << k;
    EXPECT_EQ(cv::countNonZero(held[k].right.bits != whole[k].right.bits), 0) << "level " << k;
  }
  // At 2.5 the second level, begun at 2 and expected to take 1 ms, would end past it.
  now = 0.0;
  EXPECT_TRUE(buildLabelPyramid(exact, dilation, 3, ids, {clock, 2.5}).empty());
  EXPECT_EQ(now, 3.0) << "the clock was read once after the first level, and no second level was built";
  // A single level (no dilation) is the labels themselves, whatever the budget.
  now = 0.0;
  EXPECT_EQ(buildLabelPyramid(exact, {0}, 3, ids, {clock, 0.5}).size(), 1u);
}
