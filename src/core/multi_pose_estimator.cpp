#include "stereo_ga_pose/core/multi_pose_estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace
{
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

/// Calls f(x, y) for each pixel of `size` inside the ellipse about `uv` with radii scale * (rx, ry) + 1.
template <typename F>
void forDisc(const cv::Size& size, const Eigen::Vector2d& uv, double rx, double ry, double scale, F f)
{
  const double ax = scale * rx + 1.0, ay = scale * ry + 1.0;
  const int x0 = std::max(0, static_cast<int>(std::floor(uv.x() - ax)));
  const int x1 = std::min(size.width - 1, static_cast<int>(std::ceil(uv.x() + ax)));
  const int y0 = std::max(0, static_cast<int>(std::floor(uv.y() - ay)));
  const int y1 = std::min(size.height - 1, static_cast<int>(std::ceil(uv.y() + ay)));
  for (int y = y0; y <= y1; ++y)
  {
    const double dy = (y - uv.y()) / ay;
    for (int x = x0; x <= x1; ++x)
    {
      const double dx = (x - uv.x()) / ax;
      if (dx * dx + dy * dy <= 1.0)
      {
        f(x, y);
      }
    }
  }
}
}  // namespace

std::vector<ColorClass> sharedColorClasses(const std::vector<const ObjectModel*>& models,
                                           std::vector<std::vector<int>>* bits)
{
  std::vector<ColorClass> classes;
  for (std::size_t i = 0; i < models.size(); ++i)
  {
    for (std::size_t k = 0; k < i; ++k)
    {
      if (models[k]->frame_id == models[i]->frame_id)
      {
        throw ConfigError("two models have frame_id '" + models[i]->frame_id +
                          "': each model's pose needs a frame (and topics) of its own");
      }
    }
    std::vector<int> own;
    for (const ColorClass& c : models[i]->colors)
    {
      own.push_back(addColorClass(&classes, c));
    }
    if (bits)
    {
      bits->push_back(own);
    }
  }
  if (classes.size() > static_cast<std::size_t>(kMaxColors))
  {
    throw ConfigError("the models have " + std::to_string(classes.size()) + " distinct colour classes, but at most " +
                      std::to_string(kMaxColors) +
                      " fit the shared label image: give models the same classes where they share a colour");
  }
  return classes;
}

MultiPoseEstimator::MultiPoseEstimator(std::vector<std::unique_ptr<PoseEstimator>> estimators)
    : estimators_(std::move(estimators))
{
  if (estimators_.empty())
  {
    throw ConfigError("no object model to estimate");
  }
  std::vector<const ObjectModel*> models;
  for (const auto& e : estimators_)
  {
    if (!e)
    {
      throw ConfigError("MultiPoseEstimator: a null estimator");
    }
    if (estimators_.size() > 1 && e->params().colors.adapt)
    {
      throw ConfigError("colors.adapt needs a single model: with several models ('" + e->model().frame_id +
                        "' among them) one classification serves them all, so no model may turn its hue windows");
    }
    models.push_back(&e->model());
  }
  colors_ = sharedColorClasses(models, &union_bit_);
  for (const std::vector<int>& bits : union_bit_)
  {
    BitMap map;
    bool consecutive = true;
    for (std::size_t c = 0; c < bits.size(); ++c)
    {
      consecutive = consecutive && bits[c] == bits[0] + static_cast<int>(c);
    }
    // The model's colours are the shared image's first bits, in order: it reads the shared image itself. The other
    // models' bits above them are never looked at (every reader tests a model's own colour bits).
    map.as_is = consecutive && bits[0] == 0;
    map.shift = consecutive ? bits[0] : -1;
    map.mask = static_cast<std::uint8_t>((1u << bits.size()) - 1u);
    for (int v = 0; v < 256; ++v)
    {
      int out = 0;
      for (std::size_t c = 0; c < bits.size(); ++c)
      {
        out |= ((v >> bits[c]) & 1) << c;
      }
      map.lut[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(out);
    }
    maps_.push_back(map);
  }
  classifier_ = std::make_unique<LabelClassifier>(colors_);
}

LabelImage MultiPoseEstimator::modelLabels(std::size_t i, const LabelImage& shared, const cv::Rect& box) const
{
  const BitMap& map = maps_[i];
  if (map.as_is)
  {
    return shared;
  }
  // A plain loop, not cv::LUT: OpenCV would hand an image this size to its worker threads, whose wake-ups and
  // spinning cost more than the lookup on a small machine. Consecutive bits are a shift and a mask.
  const int shift = map.shift;
  const std::uint8_t mask = map.mask;
  const std::uint8_t* lut = map.lut.data();
  LabelImage out = pooledLabels(shared.bits.rows, shared.bits.cols);
  if (box.area() < shared.bits.rows * shared.bits.cols)
  {
    out.bits.setTo(0);  // nothing was classified outside `box`
  }
  // Locals: a byte store may alias any field, which would stop the vectoriser.
  const int x0 = box.x, x1 = box.x + box.width;
  for (int y = box.y; y < box.y + box.height; ++y)
  {
    const std::uint8_t* __restrict src = shared.bits.ptr<std::uint8_t>(y);
    std::uint8_t* __restrict dst = out.bits.ptr<std::uint8_t>(y);
    if (shift >= 0)
    {
      for (int x = x0; x < x1; ++x)
      {
        dst[x] = static_cast<std::uint8_t>((src[x] >> shift) & mask);
      }
    }
    else
    {
      for (int x = x0; x < x1; ++x)
      {
        dst[x] = lut[src[x]];
      }
    }
  }
  return out;
}

std::vector<PoseEstimate> MultiPoseEstimator::estimate(const cv::Mat& left, const cv::Mat& right, PixelOrder order,
                                                       const FrameOptions& opt)
{
  if (estimators_.size() == 1)
  {
    return {estimators_[0]->estimate(left, right, order, opt)};
  }
  const auto t0 = Clock::now();
  const StereoRig& rig = estimators_[0]->rig();
  const cv::Mat images[2] = {left, right};
  LabelImage shared[2];
  cv::Rect box[2];  // around everything classified
  double classified = 0.0;
  for (int cam = 0; cam < 2; ++cam)
  {
    // Each model's region (its tracking window, or the whole image when it searches cold), each pixel once: less
    // than a bounding box around windows far apart.
    const cv::Rect full(0, 0, rig.camera(cam).width, rig.camera(cam).height);
    std::vector<cv::Rect> regions;
    for (const auto& e : estimators_)
    {
      regions.push_back(e->classificationRegion(cam) & full);
    }
    shared[cam] = classifyCameraImage(*classifier_, rig, images[cam], order, cam, regions);
    for (const cv::Rect& r : regions)
    {
      box[cam] = box[cam].area() > 0 ? (box[cam] | r) : r;
    }
    forEachRegionRun(regions, full.height, [&](int, int x0, int x1) { classified += x1 - x0; });
  }
  const double classify_ms = msSince(t0);
  const double fraction =
      classified / (static_cast<double>(left.total()) + static_cast<double>(right.total()));  // both clipped

  const auto run = [&](std::size_t i, const LabelImage labels[2])
  {
    StereoFrame frame;
    frame.images[0] = left;
    frame.images[1] = right;
    frame.labels = StereoLabels(modelLabels(i, labels[0], box[0]), modelLabels(i, labels[1], box[1]));
    PoseEstimate e = estimators_[i]->estimateFrame(std::move(frame), opt);
    e.timing.classify_ms = classify_ms;
    e.classified_fraction = fraction;
    return e;
  };
  std::vector<PoseEstimate> out;
  for (std::size_t i = 0; i < estimators_.size(); ++i)
  {
    out.push_back(run(i, shared));
  }

  // The exclusion pass, best fitness first. With fewer than two valid poses no ball can serve two.
  const auto valid = std::count_if(out.begin(), out.end(), [](const PoseEstimate& e) { return e.valid; });
  if (valid >= 2)
  {
    std::vector<std::size_t> order_of(estimators_.size());
    std::iota(order_of.begin(), order_of.end(), 0);
    std::stable_sort(order_of.begin(), order_of.end(),
                     [&](std::size_t a, std::size_t b) { return out[a].fitness > out[b].fitness; });
    cv::Mat claims[2];  // the claimed colour bits per pixel
    for (int cam = 0; cam < 2; ++cam)
    {
      claims[cam] = pooledLabels(shared[cam].bits.rows, shared[cam].bits.cols).bits;
      claims[cam].setTo(0);
    }
    for (std::size_t i : order_of)
    {
      if (out[i].valid && conflicts(i, out[i], claims))
      {
        LabelImage rest[2];
        for (int cam = 0; cam < 2; ++cam)
        {
          rest[cam] = pooledLabels(shared[cam].bits.rows, shared[cam].bits.cols);
          const std::size_t n = shared[cam].bits.total();  // pooled label images are continuous
          const std::uint8_t* __restrict src = shared[cam].bits.ptr<std::uint8_t>();
          const std::uint8_t* __restrict taken = claims[cam].ptr<std::uint8_t>();
          std::uint8_t* __restrict dst = rest[cam].bits.ptr<std::uint8_t>();
          for (std::size_t k = 0; k < n; ++k)
          {
            dst[k] = static_cast<std::uint8_t>(src[k] & ~taken[k]);
          }
        }
        estimators_[i]->dropTrack();
        out[i] = run(i, rest);
        out[i].excluded = true;
      }
      if (out[i].valid)
      {
        claim(i, out[i], claims);
      }
    }
  }
  const double all_ms = msSince(t0);
  for (PoseEstimate& e : out)
  {
    e.timing.total_ms = all_ms;  // the frame's cost: the shared classification and every model's search
  }
  return out;
}

template <typename F>
void MultiPoseEstimator::forEachBall(std::size_t i, const PoseEstimate& e, F f) const
{
  const PoseEstimator& est = *estimators_[i];
  for (const Sphere& s : est.model().spheres)
  {
    const std::uint8_t bit = static_cast<std::uint8_t>(1u << union_bit_[i][s.color]);
    const Eigen::Vector3d p = e.search_pose.apply(s.center);
    for (int cam = 0; cam < 2; ++cam)
    {
      Eigen::Vector2d uv;
      double rx = 0.0, ry = 0.0;
      if (est.rig().projectSphere(cam, p, s.radius, &uv, &rx, &ry) && f(cam, bit, uv, rx, ry))
      {
        return;
      }
    }
  }
}

bool MultiPoseEstimator::conflicts(std::size_t i, const PoseEstimate& e, const cv::Mat claims[2]) const
{
  bool conflict = false;
  forEachBall(i, e,
              [&](int cam, std::uint8_t bit, const Eigen::Vector2d& uv, double rx, double ry)
              {
                int all = 0, taken = 0;
                forDisc(claims[cam].size(), uv, rx, ry, 1.0,
                        [&](int x, int y)
                        {
                          ++all;
                          taken += (claims[cam].at<std::uint8_t>(y, x) & bit) != 0;
                        });
                conflict = all > 0 && taken > kConflictShare * all;
                return conflict;  // one ball is enough
              });
  return conflict;
}

void MultiPoseEstimator::claim(std::size_t i, const PoseEstimate& e, cv::Mat claims[2]) const
{
  forEachBall(i, e,
              [&](int cam, std::uint8_t bit, const Eigen::Vector2d& uv, double rx, double ry)
              {
                forDisc(claims[cam].size(), uv, rx, ry, kClaimScale,
                        [&](int x, int y) { claims[cam].at<std::uint8_t>(y, x) |= bit; });
                return false;
              });
}

void MultiPoseEstimator::reset()
{
  for (auto& e : estimators_)
  {
    e->reset();
  }
}

void MultiPoseEstimator::setRig(const StereoRig& rig, bool keep_track)
{
  for (auto& e : estimators_)
  {
    e->setRig(rig, keep_track);
  }
}

void MultiPoseEstimator::setMinFitness(double min_fitness)
{
  for (auto& e : estimators_)
  {
    e->setMinFitness(min_fitness);
  }
}

void MultiPoseEstimator::setFrameBudget(double max_frame_ms)
{
  for (auto& e : estimators_)
  {
    e->setFrameBudget(max_frame_ms);
  }
}

void MultiPoseEstimator::setClock(const std::function<double()>& now_ms)
{
  for (auto& e : estimators_)
  {
    e->setClock(now_ms);
  }
}

}  // namespace stereo_ga_pose
