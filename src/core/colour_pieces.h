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
/// A connected piece of one colour (8-connected), or several joined: its box, pixel count, sum of pixel
/// coordinates (the centroid times the area), and how many of its pixels lie on each side of its box (the left and
/// right columns, the top and bottom rows): a piece cut straight by an occluder has many on the cut side.
struct Group
{
  cv::Rect box;
  double area = 0.0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int left = 0, right = 0, top = 0, bottom = 0;
};

/// Piece b taken into piece a (the pieces share no pixel): the box of both, their pixels and sums, and on each side
/// of the joined box the pixels of each piece whose own box reaches that side.
void join(Group& a, const Group& b);

/// Per colour of `colours` (each a mask of label bits: a pixel is of it when it carries any of them), its pieces of
/// `min_area` pixels or more, in the order of their first pixel (rows top down, each left to right). `bits`: CV_8U.
std::vector<std::vector<Group>> piecesOf(const cv::Mat& bits, const std::vector<std::uint8_t>& colours, int min_area);

}  // namespace detail
}  // namespace stereo_ga_pose
