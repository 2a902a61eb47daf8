#include "stereo_ga_pose/backends/cpu_fast.h"

#include <algorithm>
#include <cmath>

namespace stereo_ga_pose
{
namespace
{
// Hits among `n` points at centre + (rx, ry) * offset, with the reference's nearest-pixel rule
// floor(x + 0.5) and r = 0 outside the image; the range test comes first so the cast is exact.
inline int countHits(const std::uint8_t* img, int w, int h, std::uint8_t bit, double cx, double cy, double rx,
                     double ry, const double* ox, const double* oy, std::size_t n, double max_ox, double max_oy)
{
  int hits = 0;
  // When the whole pattern is inside the image (rounding is monotone, so the extreme offsets bound every
  // point, and a pixel of margin covers the 0.5 shift), the per-point range test is skipped.
  if (cx - rx * max_ox >= 1.0 && cy - ry * max_oy >= 1.0 && cx + rx * max_ox < w - 2.0 && cy + ry * max_oy < h - 2.0)
  {
    for (std::size_t k = 0; k < n; ++k)
    {
      const int u = static_cast<int>(cx + rx * ox[k] + 0.5);
      const int v = static_cast<int>(cy + ry * oy[k] + 0.5);
      hits += (img[v * w + u] & bit) != 0;
    }
    return hits;
  }
  const double wd = w, hd = h;
  for (std::size_t k = 0; k < n; ++k)
  {
    const double u = cx + rx * ox[k] + 0.5;
    const double v = cy + ry * oy[k] + 0.5;
    if (u >= 0.0 && v >= 0.0 && u < wd && v < hd)
    {
      hits += (img[static_cast<int>(v) * w + static_cast<int>(u)] & bit) != 0;
    }
  }
  return hits;
}
}  // namespace

void CpuFastBackend::configure(const EvaluationSetup& setup)
{
  setup_ = setup;
  in_x_.clear();
  in_y_.clear();
  out_x_.clear();
  out_y_.clear();
  for (const auto& o : setup.inner_offsets)
  {
    in_x_.push_back(o.x());
    in_y_.push_back(o.y());
  }
  for (const auto& o : setup.outer_offsets)
  {
    out_x_.push_back(o.x());
    out_y_.push_back(o.y());
  }
  max_ox_ = max_oy_ = 0.0;
  for (const auto* v : {&in_x_, &out_x_})
  {
    for (double x : *v)
    {
      max_ox_ = std::max(max_ox_, std::abs(x));
    }
  }
  for (const auto* v : {&in_y_, &out_y_})
  {
    for (double y : *v)
    {
      max_oy_ = std::max(max_oy_, std::abs(y));
    }
  }
}

void CpuFastBackend::upload(const LabelImage& left, const LabelImage& right)
{
  const LabelImage* in[2] = {&left, &right};
  for (int i = 0; i < 2; ++i)
  {
    labels_[i] = in[i]->bits.isContinuous() ? in[i]->bits : in[i]->bits.clone();
  }
}

StereoCounts CpuFastBackend::countOne(const Pose& pose) const
{
  StereoCounts c;
  const Eigen::Matrix3d R = pose.q.normalized().toRotationMatrix();
  const int points = setup_.pointsPerCamera();
  for (int cam = 0; cam < 2; ++cam)
  {
    CameraCounts& cc = c.cam[cam];
    cc.points = points;
    const cv::Mat& img = labels_[cam];
    for (std::size_t s = 0; s < setup_.spheres.size(); ++s)
    {
      Eigen::Vector2d uv;
      double rx, ry;
      if (!projectTerm(setup_, R, pose, s, cam, &uv, &rx, &ry))
      {
        continue;
      }
      const std::uint8_t bit = setup_.spheres[s].color_bit;
      cc.inner_hits += countHits(img.data, img.cols, img.rows, bit, uv.x(), uv.y(), rx, ry, in_x_.data(), in_y_.data(),
                                 in_x_.size(), max_ox_, max_oy_);
      cc.outer_hits += countHits(img.data, img.cols, img.rows, bit, uv.x(), uv.y(), rx, ry, out_x_.data(),
                                 out_y_.data(), out_x_.size(), max_ox_, max_oy_);
    }
  }
  return c;
}

void CpuFastBackend::evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts)
{
  counts.resize(poses.size());
  const auto score = [&](std::size_t b, std::size_t e)
  {
    for (std::size_t i = b; i < e; ++i)
    {
      counts[i] = countOne(poses[i]);
    }
  };
  if (poses.size() < kMinParallel)
  {
    score(0, poses.size());
  }
  else
  {
    pool_.parallelFor(poses.size(), score);
  }
}

}  // namespace stereo_ga_pose
