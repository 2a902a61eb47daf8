// Colour calibration: windows refitted from a camera with a badly wrong white balance find the
// marker again; boxes give the same windows as a pose; overlapping colours and empty balls are refused by name.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/color_adaptation.h"
#include "stereo_ga_pose/core/color_calibration.h"
#include "stereo_ga_pose/core/evaluation.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
struct CastScene
{
  ObjectModel model = defaultModel();
  RenderOptions options;
  std::unique_ptr<StereoRenderer> renderer;
  std::vector<Pose> poses;
  std::vector<std::array<cv::Mat, 2>> images;

  explicit CastScene(std::array<double, 3> gain, int count)
  {
    options.channel_gain = gain;
    renderer = std::make_unique<StereoRenderer>(model, options);
    std::mt19937_64 rng(5);
    for (int i = 0; i < count; ++i)
    {
      poses.push_back(renderer->randomPose(rng, 0.5, 1.0, 40.0));
      std::array<cv::Mat, 2> im;
      renderer->render(poses.back(), SceneExtras(), 40 + i, &im[0], &im[1]);
      images.push_back(im);
    }
  }
  double truthFitness(const std::vector<ColorClass>& colors, int i) const
  {
    const EvaluationSetup setup = EvaluationSetup::build(model, renderer->rig());
    const LabelImage labels[2] = {classify(images[i][0], PixelOrder::BGR, colors),
                                  classify(images[i][1], PixelOrder::BGR, colors)};
    return fitnessFromCounts(countPose(setup, labels, poses[i]));
  }
};
}  // namespace

TEST(ColorCalibration, RefitsTheWindowsOfAWrongWhiteBalance)
{
  // x1.4 on red, x0.65 on blue: the grey background turns orange and saturated, the balls' hues shift.
  const CastScene s({1.4, 1.0, 0.65}, 4);
  std::vector<ColorSamples> samples;
  const cv::Mat first[2] = {s.images[0][0], s.images[0][1]};
  sampleAtPose(s.model, s.renderer->rig(), first, PixelOrder::BGR, s.poses[0], &samples);
  ASSERT_EQ(samples.size(), s.model.colors.size());
  for (const ColorSamples& c : samples)
  {
    EXPECT_GT(c.inner.size(), 100u);
    EXPECT_GT(c.ring.size(), 100u);
  }
  const ColorCalibration cal = fitColors(s.model, samples);
  ASSERT_EQ(cal.fits.size(), 4u);
  for (const ColorFit& f : cal.fits)
  {
    EXPECT_GE(f.inner_match_after, 0.95) << f.name;
    EXPECT_LE(f.ring_match_after, 0.02) << f.name;
  }
  // On the pairs not used for the fit, the truth scores near perfect with the refitted windows: far above what
  // the model's own windows give.
  double before = 0.0, after = 0.0;
  for (int i = 1; i < 4; ++i)
  {
    before += s.truthFitness(s.model.colors, i) / 3.0;
    after += s.truthFitness(cal.colors(), i) / 3.0;
  }
  EXPECT_GE(after, 0.47);
  EXPECT_LT(before, after - 0.05);
  // Windows of different colours never overlap.
  for (const ColorClass& a : cal.colors())
  {
    for (const ColorClass& b : cal.colors())
    {
      if (a.name != b.name)
      {
        EXPECT_FALSE(hueInWindow(a.hueCentreDeg(), b.hue_lo_deg, b.hue_hi_deg)) << a.name << " in " << b.name;
      }
    }
  }
}

TEST(ColorCalibration, BoxesGiveTheWindowsAPoseGives)
{
  const CastScene s({0.75, 1.35, 1.0}, 1);  // x1.35 on green, x0.75 on red
  std::vector<ColorSamples> at_pose, in_boxes(s.model.colors.size());
  const cv::Mat im[2] = {s.images[0][0], s.images[0][1]};
  sampleAtPose(s.model, s.renderer->rig(), im, PixelOrder::BGR, s.poses[0], &at_pose);
  for (std::size_t k = 0; k < s.model.spheres.size(); ++k)
  {
    const Sphere& sp = s.model.spheres[k];
    for (int cam = 0; cam < 2; ++cam)
    {
      Eigen::Vector2d uv;
      double rx = 0, ry = 0;
      ASSERT_TRUE(
          s.renderer->rig().projectSphere(cam, s.poses[0].q * sp.center + s.poses[0].t, sp.radius, &uv, &rx, &ry));
      const cv::Rect box(static_cast<int>(std::lround(uv.x() - rx)), static_cast<int>(std::lround(uv.y() - ry)),
                         static_cast<int>(std::lround(2 * rx)), static_cast<int>(std::lround(2 * ry)));
      sampleInBox(im[cam], PixelOrder::BGR, box, &in_boxes[static_cast<std::size_t>(sp.color)]);
    }
  }
  const ColorCalibration a = fitColors(s.model, at_pose), b = fitColors(s.model, in_boxes);
  for (std::size_t c = 0; c < a.fits.size(); ++c)
  {
    EXPECT_NEAR(a.fits[c].after.hueCentreDeg(), b.fits[c].after.hueCentreDeg(), 4.0) << a.fits[c].name;
    EXPECT_NEAR(a.fits[c].after.min_saturation, b.fits[c].after.min_saturation, 0.1) << a.fits[c].name;
    EXPECT_GE(b.fits[c].inner_match_after, 0.95) << b.fits[c].name;
  }
  expectError<InputError>([&] { sampleInBox(im[0], PixelOrder::BGR, cv::Rect(700, 10, 20, 20), &in_boxes[0]); },
                          {"box [700, 10, 20, 20]", "does not overlap", "640x480"});
}

TEST(ColorCalibration, RefusesEmptyBallsAndInseparableColours)
{
  const ObjectModel model = defaultModel();
  std::vector<ColorSamples> samples(model.colors.size());
  for (std::size_t c = 0; c < samples.size(); ++c)
  {
    // Each colour a saturated hue of its own, red the same hue as yellow.
    const int hue = static_cast<int>(model.colors[c == 0 ? 3 : c].hueCentreDeg());
    const cv::Vec3b px = [&]
    {
      cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue / 2, 230, 220)), rgb;
      cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB);
      return rgb.at<cv::Vec3b>(0, 0);
    }();
    samples[c].inner.assign(200, px);
    samples[c].ring.assign(200, cv::Vec3b(120, 118, 115));
  }
  expectError<ConfigError>([&] { fitColors(model, samples); }, {"'red'", "'yellow'", "overlap in hue"});
  // Apart by a few degrees, the margins overlap but the hues do not: the boundary goes between them.
  {
    std::vector<ColorSamples> near = samples;
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(22, 230, 220)), rgb;  // 44 degrees, yellow's at 54
    cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB);
    near[0].inner.assign(200, rgb.at<cv::Vec3b>(0, 0));
    const ColorCalibration cal = fitColors(model, near);
    EXPECT_GE(cal.fits[0].inner_match_after, 0.99);
    EXPECT_GE(cal.fits[3].inner_match_after, 0.99);
    EXPECT_LT(cal.fits[0].after.hue_hi_deg, cal.fits[3].after.hue_lo_deg);
    EXPECT_NE(cal.fits[0].note.find("split with 'yellow'"), std::string::npos) << cal.fits[0].note;
  }
  samples[0].inner.clear();
  expectError<ConfigError>([&] { fitColors(model, samples); }, {"colour 'red'", "0 saturated pixels"});
}

TEST(ColorCalibration, TheWrittenModelLoadsBackUnchanged)
{
  ObjectModel m = defaultModel();
  m.colors[0].hue_lo_deg = 351.25f;
  m.colors[0].min_saturation = 0.62f;
  const ObjectModel back = ObjectModel::fromYamlString(m.toYaml(), "written");
  ASSERT_EQ(back.colors.size(), m.colors.size());
  for (std::size_t c = 0; c < m.colors.size(); ++c)
  {
    EXPECT_EQ(back.colors[c].name, m.colors[c].name);
    EXPECT_FLOAT_EQ(back.colors[c].hue_lo_deg, m.colors[c].hue_lo_deg);
    EXPECT_FLOAT_EQ(back.colors[c].hue_hi_deg, m.colors[c].hue_hi_deg);
    EXPECT_FLOAT_EQ(back.colors[c].min_saturation, m.colors[c].min_saturation);
    EXPECT_FLOAT_EQ(back.colors[c].min_value, m.colors[c].min_value);
  }
  ASSERT_EQ(back.spheres.size(), m.spheres.size());
  for (std::size_t k = 0; k < m.spheres.size(); ++k)
  {
    EXPECT_EQ(back.spheres[k].name, m.spheres[k].name);
    EXPECT_EQ(back.spheres[k].color, m.spheres[k].color);
    EXPECT_LT((back.spheres[k].center - m.spheres[k].center).norm(), 1e-9);
    EXPECT_DOUBLE_EQ(back.spheres[k].radius, m.spheres[k].radius);
  }
  EXPECT_EQ(back.frame_id, m.frame_id);
  EXPECT_EQ(back.sampling.inner_points, m.sampling.inner_points);
  EXPECT_EQ(back.sampling.inner_radii, m.sampling.inner_radii);
}

namespace
{
// The ramp's end: a camera whose white balance drifted to red x0.7, green x1.4. Measured over the last 10 of 40
// frames: 2 found with the model's windows, 10 with colors.adapt (the yellow ball's hue drifts past 30 degrees).
constexpr double kRampRed = 0.7, kRampGreen = 1.4, kRampBlue = 1.0;

std::vector<cv::Vec3b> ballPixels(double hue_deg, int n = 24)
{
  std::vector<cv::Vec3b> v;
  for (int i = 0; i < n; ++i)
  {
    const cv::Vec3b bgr = bgrFromHsv(hue_deg + 0.5 * (i % 5 - 2), 0.8, 0.4 + 0.02 * (i % 10));
    v.emplace_back(bgr[2], bgr[1], bgr[0]);
  }
  return v;
}
}  // namespace

// colors.adapt's arithmetic: the first confident frame sets the reference, the window then turns by a smoothed share
// of the drift, never past adapt_max_deg; another colour's pixels do not move it; reset() restores the model's.
TEST(ColorAdaptation, FollowsADriftWithinItsBoundAndResets)
{
  ColorClass red;
  red.name = "red";
  red.hue_lo_deg = 340.0f;
  red.hue_hi_deg = 20.0f;
  red.min_saturation = 0.5f;
  red.min_value = 0.15f;
  ColorAdapter a({red});
  ColorAdaptParams p;
  p.adapt = true;
  p.adapt_rate = 0.5;
  p.adapt_max_deg = 10.0;
  EXPECT_FALSE(a.update({ColorSamples{ballPixels(5.0), {}}}, p)) << "the first frame only sets the reference";
  for (int i = 0; i < 12; ++i)
  {
    a.update({ColorSamples{ballPixels(9.0), {}}}, p);
  }
  EXPECT_NEAR(a.offsetsDeg()[0], 4.0, 0.05);
  EXPECT_NEAR(a.colors()[0].hue_lo_deg, 344.0, 0.1);
  EXPECT_NEAR(a.colors()[0].hue_hi_deg, 24.0, 0.1);
  for (int i = 0; i < 12; ++i)
  {
    a.update({ColorSamples{ballPixels(40.0), {}}},
             p);  // inside the window widened by the slack: followed, up to the bound
  }
  EXPECT_DOUBLE_EQ(a.offsetsDeg()[0], 10.0);
  EXPECT_FALSE(a.update({ColorSamples{ballPixels(200.0), {}}}, p)) << "a blue occluder's pixels are not the ball's";
  EXPECT_FALSE(a.update({ColorSamples{ballPixels(5.0, ColorAdapter::kMinPixels - 1), {}}}, p)) << "too few pixels";
  EXPECT_TRUE(a.reset());
  EXPECT_FLOAT_EQ(a.colors()[0].hue_lo_deg, 340.0f);
  EXPECT_FLOAT_EQ(a.colors()[0].hue_hi_deg, 20.0f);
  EXPECT_DOUBLE_EQ(a.largestOffsetDeg(), 0.0);
  EXPECT_FALSE(a.reset());
}

// A slow lighting ramp on a moving marker, tracked: the camera's white balance drifts from neutral to a strong cast
// over 40 frames. With the model's fixed windows the balls' hues leave them and the track is lost; with
// colors.adapt the windows follow. A lost track resets the windows (the adapter's own test checks that).
TEST(ColorAdaptation, HoldsTheTrackThroughASlowWhiteBalanceRamp)
{
  const ObjectModel model = defaultModel();
  const StereoRenderer neutral(model, RenderOptions());
  const int frames = testShort() ? 20 : 40;  // short: the same cast reached in half the frames
  const std::vector<Pose> seq = neutral.movingSequence(frames, 30.0, 3);
  const std::array<double, 3> cast{kRampRed, kRampGreen, kRampBlue};
  // The ramp's frames, rendered once for both runs (the renderer's shading is most of the test's time).
  std::vector<std::pair<cv::Mat, cv::Mat>> images(static_cast<std::size_t>(frames));
  for (int i = 0; i < frames; ++i)
  {
    const double t = static_cast<double>(i) / (frames - 1);
    RenderOptions ro;
    for (int c = 0; c < 3; ++c)
    {
      ro.channel_gain[static_cast<std::size_t>(c)] = 1.0 + t * (cast[static_cast<std::size_t>(c)] - 1.0);
    }
    auto& [l, r] = images[static_cast<std::size_t>(i)];
    StereoRenderer(model, ro).render(seq[static_cast<std::size_t>(i)], SceneExtras(), static_cast<std::uint64_t>(i), &l,
                                     &r);
  }
  int good_last[2] = {0, 0};
  double shift[2] = {0.0, 0.0};
  for (int adapt = 0; adapt < 2; ++adapt)
  {
    EstimatorParams p = unbudgeted();
    p.tracking.enabled = true;
    p.colors.adapt = adapt == 1;
    // Under this cast the yellow ball's pixels join the green window and the balls' outlines alone (the occlusion
    // rule's merged spheres) would hold the track: off here, so that only the windows decide.
    p.occlusion.min_outline_support = 2.0;
    const auto est = makePoseEstimator(model, neutral.rig(), p);
    for (int i = 0; i < frames; ++i)
    {
      const auto& [l, r] = images[static_cast<std::size_t>(i)];
      const PoseEstimate e = est->estimate(l, r, PixelOrder::BGR);
      if (i >= frames - 10)
      {
        good_last[adapt] += e.valid && (e.pose.t - seq[static_cast<std::size_t>(i)].t).norm() < 0.01 ? 1 : 0;
      }
      shift[adapt] = e.hue_shift_deg;
    }
  }
  EXPECT_DOUBLE_EQ(shift[0], 0.0);
  EXPECT_LE(shift[1], EstimatorParams().colors.adapt_max_deg);
  EXPECT_LE(good_last[0], 6) << "the ramp must take the balls out of the model's windows";
  EXPECT_GE(good_last[1], 9) << "followed, the windows keep the track";
  EXPECT_GT(shift[1], 3.0);
}
