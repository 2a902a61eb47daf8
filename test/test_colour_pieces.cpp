// The colour pieces behind the blob seeds (src/core/colour_pieces.h) against OpenCV's connected components, on
// label images of widths that are and are not whole words of 64 pixels, with noise and blobs of several colours.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <random>
#include <tuple>
#include <vector>

#include "colour_pieces.h"

namespace stereo_ga_pose
{
namespace
{
// A label image: per colour bit, discs and bars at random, then single-pixel noise of random bits.
cv::Mat randomLabels(int cols, int rows, unsigned seed)
{
  std::mt19937 rng(seed);
  cv::Mat bits = cv::Mat::zeros(rows, cols, CV_8U);
  std::uniform_int_distribution<int> x(0, cols - 1), y(0, rows - 1), r(1, 9), bit(0, 3);
  for (int k = 0; k < 40; ++k)
  {
    cv::Mat layer = cv::Mat::zeros(rows, cols, CV_8U);
    const cv::Point c(x(rng), y(rng));
    if (k % 3 == 0)
    {
      cv::rectangle(layer, c, c + cv::Point(r(rng) * 7, r(rng)), 255, cv::FILLED);  // runs across word boundaries
    }
    else
    {
      cv::circle(layer, c, r(rng), 255, cv::FILLED);
    }
    bits.setTo(cv::Scalar(1 << bit(rng)), layer & ~(bits > 0));
  }
  for (int k = 0; k < cols * rows / 20; ++k)
  {
    bits.at<std::uint8_t>(y(rng), x(rng)) |= static_cast<std::uint8_t>(1 << bit(rng));
  }
  return bits;
}

// area, box x y w h, sums of x and y, pixels on the box's left and right columns, top and bottom rows
using Stats = std::tuple<int, int, int, int, int, long, long, int, int, int, int>;

std::vector<Stats> expected(const cv::Mat& bits, std::uint8_t colour, int min_area)
{
  cv::Mat mask = (bits & colour) > 0, labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  const std::size_t m = static_cast<std::size_t>(n);
  std::vector<long> sx(m, 0), sy(m, 0);
  std::vector<int> left(m, 0), right(m, 0), top(m, 0), bottom(m, 0);
  for (int v = 0; v < labels.rows; ++v)
  {
    for (int u = 0; u < labels.cols; ++u)
    {
      const int i = labels.at<int>(v, u);
      const std::size_t k = static_cast<std::size_t>(i);
      sx[k] += u;
      sy[k] += v;
      left[k] += u == stats.at<int>(i, cv::CC_STAT_LEFT) ? 1 : 0;
      right[k] += u == stats.at<int>(i, cv::CC_STAT_LEFT) + stats.at<int>(i, cv::CC_STAT_WIDTH) - 1 ? 1 : 0;
      top[k] += v == stats.at<int>(i, cv::CC_STAT_TOP) ? 1 : 0;
      bottom[k] += v == stats.at<int>(i, cv::CC_STAT_TOP) + stats.at<int>(i, cv::CC_STAT_HEIGHT) - 1 ? 1 : 0;
    }
  }
  std::vector<Stats> out;
  for (int i = 1; i < n; ++i)
  {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    const std::size_t k = static_cast<std::size_t>(i);
    if (area >= min_area)
    {
      out.emplace_back(area, stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT), sx[k], sy[k], left[k],
                       right[k], top[k], bottom[k]);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ColourPieces, MatchOpenCvConnectedComponentsAtAnyWidth)
{
  const std::vector<std::uint8_t> colours = {1, 2, 4, 8, 1 | 8};
  for (const cv::Size size :
       {cv::Size(640, 48), cv::Size(641, 37), cv::Size(100, 40), cv::Size(200, 31), cv::Size(67, 50), cv::Size(7, 9)})
  {
    for (unsigned seed = 1; seed <= 3; ++seed)
    {
      const cv::Mat bits = randomLabels(size.width, size.height, seed);
      for (const int min_area : {1, 4})
      {
        const auto pieces = detail::piecesOf(bits, colours, min_area);
        ASSERT_EQ(pieces.size(), colours.size());
        for (std::size_t c = 0; c < colours.size(); ++c)
        {
          std::vector<Stats> got;
          for (const detail::Group& g : pieces[c])
          {
            got.emplace_back(static_cast<int>(g.area), g.box.x, g.box.y, g.box.width, g.box.height,
                             std::lround(g.sum.x()), std::lround(g.sum.y()), g.left, g.right, g.top, g.bottom);
          }
          std::sort(got.begin(), got.end());
          EXPECT_EQ(got, expected(bits, colours[c], min_area))
              << size.width << " x " << size.height << ", seed " << seed << ", colour " << int(colours[c]);
        }
      }
    }
  }
}

// Pieces that start apart and join further down (a U, a V joined only diagonally, a comb), so that a piece's figures
// are those of several pieces taken together: its box's sides count the pixels of each part that reaches them.
TEST(ColourPieces, PiecesJoinedLowerDownKeepEveryPartsFigures)
{
  cv::Mat bits = cv::Mat::zeros(40, 140, CV_8U);
  cv::rectangle(bits, cv::Rect(2, 5, 3, 20), cv::Scalar(1), cv::FILLED);   // U: left arm from row 5
  cv::rectangle(bits, cv::Rect(12, 2, 2, 23), cv::Scalar(1), cv::FILLED);  // right arm from row 2, taller
  cv::rectangle(bits, cv::Rect(2, 25, 12, 2), cv::Scalar(1), cv::FILLED);  // the bottom that joins them
  cv::line(bits, cv::Point(30, 3), cv::Point(40, 13), cv::Scalar(1));      // V: two diagonals meeting at a corner
  cv::line(bits, cv::Point(50, 3), cv::Point(41, 12), cv::Scalar(1));
  for (int x = 70; x < 130; x += 4)
  {
    cv::line(bits, cv::Point(x, 4 + x % 7), cv::Point(x, 30), cv::Scalar(1));  // comb: teeth of several heights
  }
  cv::line(bits, cv::Point(70, 31), cv::Point(126, 31), cv::Scalar(1));
  for (const int min_area : {1, 4})
  {
    std::vector<Stats> got;
    const auto pieces = detail::piecesOf(bits, {1}, min_area);
    for (const detail::Group& g : pieces[0])
    {
      got.emplace_back(static_cast<int>(g.area), g.box.x, g.box.y, g.box.width, g.box.height, std::lround(g.sum.x()),
                       std::lround(g.sum.y()), g.left, g.right, g.top, g.bottom);
    }
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, expected(bits, 1, min_area));
    EXPECT_EQ(got.size(), 3u);
  }
}

TEST(ColourPieces, EmptyAndFullImages)
{
  const std::vector<std::uint8_t> colours = {2};
  EXPECT_TRUE(detail::piecesOf(cv::Mat::zeros(30, 130, CV_8U), colours, 1)[0].empty());
  const auto full = detail::piecesOf(cv::Mat(30, 130, CV_8U, cv::Scalar(2)), colours, 1);
  ASSERT_EQ(full[0].size(), 1u);
  EXPECT_EQ(full[0][0].area, 30.0 * 130.0);
  EXPECT_EQ(full[0][0].box, cv::Rect(0, 0, 130, 30));
  EXPECT_EQ(full[0][0].left, 30);
  EXPECT_EQ(full[0][0].right, 30);
  EXPECT_EQ(full[0][0].top, 130);
  EXPECT_EQ(full[0][0].bottom, 130);
}

}  // namespace
}  // namespace stereo_ga_pose
