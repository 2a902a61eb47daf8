// The outline evidence of a ball merged with background of its own colour (src/core/outline.h): its support
// and the circles found by it, on a shaded ball drawn on a textured patch of the same hue.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "outline.h"

namespace stereo_ga_pose
{
namespace
{
constexpr std::uint8_t kBit = 8;

// A 200 x 200 patch of one hue (50 degrees) at saturation 0.6 whose brightness wanders (a photo's through the hue,
// as `scripts/povray_scenes.py` makes for photo_same_hue), with sensor noise; with a ball, a Lambertian-shaded disc
// of the same hue at saturation 0.85 lit from above left, softly (light wrapped round it). Every pixel carries the
// colour's label: the ball has merged with its background.
struct Scene
{
  cv::Mat image, bits;
};

Scene patch(bool ball, const Eigen::Vector2d& c, double r, unsigned seed)
{
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  Scene s;
  cv::Mat hsv(200, 200, CV_8UC3);
  for (int y = 0; y < hsv.rows; ++y)
  {
    for (int x = 0; x < hsv.cols; ++x)
    {
      double sat = 0.6, val = 0.55 + 0.2 * std::sin(x / 17.0) * std::cos(y / 23.0) + 0.05 * std::sin((x + y) / 9.0);
      const double dx = (x - c.x()) / r, dy = (y - c.y()) / r;
      if (ball && dx * dx + dy * dy <= 1.0)
      {
        const double nz = std::sqrt(1.0 - dx * dx - dy * dy);
        const double light = -0.4 * dx - 0.5 * dy + 0.77 * nz;  // -1 to 1: wrapped round, no terminator
        sat = 0.85;
        val = 0.7 + 0.2 * light;
      }
      hsv.at<cv::Vec3b>(y, x) = cv::Vec3b(25, cv::saturate_cast<std::uint8_t>(255 * sat),
                                          cv::saturate_cast<std::uint8_t>(255 * val + noise(rng)));
    }
  }
  cv::cvtColor(hsv, s.image, cv::COLOR_HSV2BGR);
  s.bits = cv::Mat(hsv.size(), CV_8U, cv::Scalar(kBit));
  return s;
}

const Eigen::Vector2d kCentre(97.3, 103.6);
constexpr double kRadius = 14.0;
}  // namespace

TEST(Outline, SupportPeaksAtTheBallsOwnOutline)
{
  const Scene s = patch(true, kCentre, kRadius, 1);
  const double at = detail::outlineSupport(s.image, s.bits, kBit, kCentre, kRadius, kRadius);
  EXPECT_GE(at, 0.5) << "the limb's colour step all round";
  for (const Eigen::Vector2d& off : {Eigen::Vector2d(0.8 * kRadius, 0), Eigen::Vector2d(0, -0.8 * kRadius)})
  {
    EXPECT_LT(detail::outlineSupport(s.image, s.bits, kBit, kCentre + off, kRadius, kRadius), 0.6 * at)
        << "put beside the ball, the circle crosses it";
  }
  EXPECT_LT(detail::outlineSupport(s.image, s.bits, kBit, kCentre, 1.5 * kRadius, 1.5 * kRadius), 0.6 * at)
      << "too large, it lies on the patch";
  EXPECT_EQ(detail::outlineSupport(s.image, cv::Mat::zeros(s.bits.size(), CV_8U), kBit, kCentre, kRadius, kRadius), 0.0)
      << "a circle not of the colour inside is no ball of it";
}

// A nearer ball of another colour hides the right part of the ball: its rays there cross the nearer ball's outline,
// not the ball's own. Told where the nearer ball is, the support judges the outline that shows.
TEST(Outline, SupportLeavesOutTheRaysANearerBallHides)
{
  Scene s = patch(true, kCentre, kRadius, 4);
  const double whole = detail::outlineSupport(s.image, s.bits, kBit, kCentre, kRadius, kRadius);
  const Eigen::Vector3d nearer(kCentre.x() + 0.9 * kRadius, kCentre.y() - 0.2 * kRadius, 1.05 * kRadius);
  cv::circle(s.image, cv::Point(static_cast<int>(nearer.x()), static_cast<int>(nearer.y())),
             static_cast<int>(nearer.z()), cv::Scalar(200, 90, 40), cv::FILLED);
  cv::circle(s.bits, cv::Point(static_cast<int>(nearer.x()), static_cast<int>(nearer.y())),
             static_cast<int>(nearer.z()), cv::Scalar(0), cv::FILLED);
  const double hidden = detail::outlineSupport(s.image, s.bits, kBit, kCentre, kRadius, kRadius);
  const std::vector<Eigen::Vector3d> in_front = {nearer};
  const double shown = detail::outlineSupport(s.image, s.bits, kBit, kCentre, kRadius, kRadius, &in_front);
  EXPECT_LT(hidden, 0.5) << "half its inside is not of its colour";
  EXPECT_GE(shown, 0.5) << "the arc that shows is a clear outline";
  EXPECT_NEAR(shown, whole, 0.15);
  const std::vector<Eigen::Vector3d> far = {Eigen::Vector3d(20.0, 20.0, 8.0)};
  EXPECT_EQ(detail::outlineSupport(s.image, s.bits, kBit, kCentre, kRadius, kRadius, &far), hidden)
      << "a disc away from it changes nothing";
  const std::vector<Eigen::Vector3d> all = {Eigen::Vector3d(kCentre.x(), kCentre.y(), 3.0 * kRadius)};
  EXPECT_EQ(detail::outlineSupport(s.image, s.bits, kBit, kCentre, kRadius, kRadius, &all), 0.0)
      << "wholly hidden, no evidence";
}

TEST(Outline, FindsAMergedBallAndNothingOnThePatchAlone)
{
  const cv::Rect box(20, 20, 160, 160);
  const Scene with = patch(true, kCentre, kRadius, 2);
  const auto found = detail::findOutlineCircles(with.image, with.bits, kBit, box, 6.0, 30.0, 0.45, 4);
  ASSERT_FALSE(found.empty());
  EXPECT_LT((found.front().c - kCentre).norm(), 1.5);
  EXPECT_NEAR(found.front().radius_px, kRadius, 1.5);
  for (std::size_t k = 1; k < found.size(); ++k)
  {
    EXPECT_GE((found[k].c - found.front().c).norm(), 0.7 * found.front().radius_px) << "apart from the best";
    EXPECT_LE(found[k].support, found.front().support) << "the best first";
  }
  const Scene without = patch(false, kCentre, kRadius, 3);
  EXPECT_TRUE(detail::findOutlineCircles(without.image, without.bits, kBit, box, 6.0, 30.0, 0.45, 4).empty())
      << "the patch's own brightness wanders smoothly: no outline";
}

}  // namespace stereo_ga_pose
