// The connected pieces of each colour in a label image, for the blob seeds: one scan of the image finds every
// colour's pieces. Internal to the blob seeds (blob_seeds.cpp).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace stereo_ga_pose
{
namespace detail
{
/// Pixels [x0, x1) of row y.
struct Run
{
  int y, x0, x1;
};

/// A connected piece of one colour (8-connected), or several joined: its box, pixel count, sum of pixel
/// coordinates (the centroid times the area) and runs, row by row.
struct Group
{
  cv::Rect box;
  double area = 0.0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  std::vector<Run> runs;
};

/// Per colour of `colours` (each a mask of label bits: a pixel is of it when it carries any of them), its pieces of
/// `min_area` pixels or more, in the order of their first pixel (rows top down, each left to right). `bits`: CV_8U.
std::vector<std::vector<Group>> piecesOf(const cv::Mat& bits, const std::vector<std::uint8_t>& colours, int min_area);

}  // namespace detail
}  // namespace stereo_ga_pose
