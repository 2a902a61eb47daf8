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
    views_.emplace_back(bits);
  }
  // Models whose colours are not the shared image's first bits get their own label images, written by the
  // classification row by row (a copy afterwards would read the whole image once more per model).
  for (const LabelView& v : views_)
  {
    written_view_of_.push_back(v.asIs() ? -1 : static_cast<int>(written_views_.size()));
    if (!v.asIs())
    {
      written_views_.push_back(&v);
    }
  }
  classifier_ = std::make_unique<LabelClassifier>(colors_);
}

LabelImage MultiPoseEstimator::modelLabels(std::size_t i, const LabelImage& shared) const
{
  if (views_[i].asIs())
  {
    return shared;
  }
  LabelImage out = pooledLabels(shared.bits.rows, shared.bits.cols);
  for (int y = 0; y < shared.bits.rows; ++y)
  {
    views_[i].apply(shared.bits.ptr<std::uint8_t>(y), out.bits.ptr<std::uint8_t>(y), shared.bits.cols);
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
  // Each model's region: its tracking window, or the whole image when it searches cold.
  std::vector<cv::Rect> regions[2];
  bool apart = true;  // no two models' regions share a pixel in either image
  for (int cam = 0; cam < 2; ++cam)
  {
    const cv::Rect full(0, 0, rig.camera(cam).width, rig.camera(cam).height);
    for (const auto& e : estimators_)
    {
      const cv::Rect r = e->classificationRegion(cam) & full;
      for (const cv::Rect& k : regions[cam])
      {
        apart = apart && (k & r).area() == 0;
      }
      regions[cam].push_back(r);
    }
  }
  double classify_ms = 0.0, fraction = 0.0;
  const auto run = [&](std::size_t i, const LabelImage& l, const LabelImage& r)
  {
    StereoFrame frame;
    frame.images[0] = left;
    frame.images[1] = right;
    frame.labels = StereoLabels(l, r);
    PoseEstimate e = estimators_[i]->estimateFrame(std::move(frame), opt);
    e.timing.classify_ms = classify_ms;
    e.classified_fraction = fraction;
    return e;
  };
  LabelImage shared[2];  // the union's labels; only classified here when the models' regions meet
  std::vector<PoseEstimate> out;
  if (apart)
  {
    // Tracked windows apart (markers far from each other): each pixel is read by one model only, so each window is
    // classified once, with its model's colours, as that model's own estimator does: it costs what it would alone.
    for (auto& e : estimators_)
    {
      out.push_back(e->estimate(left, right, order, opt));
      classify_ms += out.back().timing.classify_ms;
      fraction += out.back().classified_fraction;
    }
    for (PoseEstimate& e : out)
    {
      e.timing.classify_ms = classify_ms;
      e.classified_fraction = fraction;
    }
  }
  else
  {
    std::vector<LabelImage> viewed[2];
    double classified = 0.0;
    for (int cam = 0; cam < 2; ++cam)
    {
      shared[cam] =
          classifyCameraImage(*classifier_, rig, images[cam], order, cam, regions[cam], written_views_, &viewed[cam]);
      forEachRegionRun(regions[cam], images[cam].rows, [&](int, int x0, int x1) { classified += x1 - x0; });
    }
    classify_ms = msSince(t0);
    fraction = classified / (static_cast<double>(left.total()) + static_cast<double>(right.total()));  // clipped
    for (std::size_t i = 0; i < estimators_.size(); ++i)
    {
      const int v = written_view_of_[i];
      out.push_back(v < 0 ? run(i, shared[0], shared[1]) : run(i, viewed[0][v], viewed[1][v]));
    }
  }

  // The exclusion pass, best fitness first. With fewer than two valid poses no ball can serve two.
  const auto valid = std::count_if(out.begin(), out.end(), [](const PoseEstimate& e) { return e.valid; });
  if (valid >= 2)
  {
    std::vector<std::size_t> order_of(estimators_.size());
    std::iota(order_of.begin(), order_of.end(), 0);
    std::stable_sort(order_of.begin(), order_of.end(),
                     [&](std::size_t a, std::size_t b) { return out[a].fitness > out[b].fitness; });
    // The claimed balls' discs: models of different colours never conflict, and far apart balls are not looked
    // at pixel by pixel, so the common case costs a few projections.
    std::vector<Disc> claims;
    for (std::size_t i : order_of)
    {
      if (out[i].valid && conflicts(i, out[i], claims))
      {
        LabelImage rest[2];
        for (int cam = 0; cam < 2; ++cam)
        {
          if (shared[cam].bits.empty())
          {
            // The windows were classified apart; a pose has left its window for another's (rare): the whole image.
            const cv::Rect full(0, 0, images[cam].cols, images[cam].rows);
            shared[cam] = classifyCameraImage(*classifier_, rig, images[cam], order, cam, {full});
          }
          cv::Mat taken = pooledLabels(shared[cam].bits.rows, shared[cam].bits.cols).bits;
          taken.setTo(0);
          for (const Disc& d : claims)
          {
            for (int y = d.y0; d.cam == cam && y <= d.y1; ++y)
            {
              for (int x = d.x0; x <= d.x1; ++x)
              {
                taken.at<std::uint8_t>(y, x) |= d.contains(x, y) ? d.bit : 0;
              }
            }
          }
          rest[cam] = pooledLabels(shared[cam].bits.rows, shared[cam].bits.cols);
          const std::size_t n = shared[cam].bits.total();  // pooled label images are continuous
          const std::uint8_t* __restrict src = shared[cam].bits.ptr<std::uint8_t>();
          const std::uint8_t* __restrict t = taken.ptr<std::uint8_t>();
          std::uint8_t* __restrict dst = rest[cam].bits.ptr<std::uint8_t>();
          for (std::size_t k = 0; k < n; ++k)
          {
            dst[k] = static_cast<std::uint8_t>(src[k] & ~t[k]);
          }
        }
        estimators_[i]->dropTrack();
        out[i] = run(i, modelLabels(i, rest[0]), modelLabels(i, rest[1]));
        out[i].excluded = true;
      }
      if (out[i].valid)
      {
        claim(i, out[i], &claims);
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

bool MultiPoseEstimator::Disc::contains(int x, int y) const
{
  const double dx = (x - u) / ax, dy = (y - v) / ay;
  return dx * dx + dy * dy <= 1.0;
}

template <typename F>
void MultiPoseEstimator::forEachBall(std::size_t i, const PoseEstimate& e, double scale, F f) const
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
      if (!est.rig().projectSphere(cam, p, s.radius, &uv, &rx, &ry))
      {
        continue;
      }
      const CameraCalibration& c = est.rig().camera(cam);
      Disc d;
      d.cam = cam;
      d.bit = bit;
      d.u = uv.x();
      d.v = uv.y();
      d.ax = scale * rx + 1.0;
      d.ay = scale * ry + 1.0;
      d.x0 = std::max(0, static_cast<int>(std::floor(d.u - d.ax)));
      d.x1 = std::min(c.width - 1, static_cast<int>(std::ceil(d.u + d.ax)));
      d.y0 = std::max(0, static_cast<int>(std::floor(d.v - d.ay)));
      d.y1 = std::min(c.height - 1, static_cast<int>(std::ceil(d.v + d.ay)));
      if (f(d))
      {
        return;
      }
    }
  }
}

bool MultiPoseEstimator::conflicts(std::size_t i, const PoseEstimate& e, const std::vector<Disc>& claims) const
{
  bool conflict = false;
  std::vector<const Disc*> near;
  forEachBall(i, e, 1.0,
              [&](const Disc& ball)
              {
                near.clear();
                for (const Disc& c : claims)
                {
                  if (c.cam == ball.cam && (c.bit & ball.bit) != 0 && c.overlaps(ball))
                  {
                    near.push_back(&c);
                  }
                }
                if (near.empty())
                {
                  return false;  // nothing of its colour claimed near it
                }
                int all = 0, taken = 0;
                for (int y = ball.y0; y <= ball.y1; ++y)
                {
                  for (int x = ball.x0; x <= ball.x1; ++x)
                  {
                    if (ball.contains(x, y))
                    {
                      ++all;
                      taken += std::any_of(near.begin(), near.end(), [&](const Disc* c) { return c->contains(x, y); });
                    }
                  }
                }
                conflict = all > 0 && taken > kConflictShare * all;
                return conflict;  // one ball is enough
              });
  return conflict;
}

void MultiPoseEstimator::claim(std::size_t i, const PoseEstimate& e, std::vector<Disc>* claims) const
{
  forEachBall(i, e, kClaimScale,
              [&](const Disc& d)
              {
                claims->push_back(d);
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
