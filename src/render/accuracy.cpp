#include "stereo_ga_pose/render/accuracy.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <functional>
#include <limits>
#include <optional>

#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/multi_pose_estimator.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/independent_scenes.h"

namespace stereo_ga_pose
{
FrameError compareToTruth(const PoseEstimate& e, const Pose& truth, const AccuracyOptions& o)
{
  FrameError f;
  f.error_m = e.pose.t - truth.t;
  f.translation_m = f.error_m.norm();
  f.rotation_deg = rotationDistance(e.pose.q, truth.q) * 180.0 / M_PI;
  f.valid = e.valid;
  f.success = e.valid && f.translation_m <= o.success_translation_m && f.rotation_deg <= o.success_rotation_deg;
  f.ms = e.timing.total_ms;
  f.stages = e.timing;
  f.attempts = e.attempts;
  f.seeds = e.seeds;
  f.spheres_refined = e.refined ? e.spheres_refined : 0;
  f.spheres_seen = e.spheres_seen;
  f.stop = e.stop;
  const Eigen::AngleAxisd turn((e.pose.q.normalized() * truth.q.normalized().conjugate()).normalized());
  const Eigen::Vector3d rot = turn.angle() * turn.axis();
  f.nees_position = nees3(f.error_m, e.covariance.topLeftCorner<3, 3>());
  f.nees_rotation = nees3(rot, e.covariance.bottomRightCorner<3, 3>());
  return f;
}

std::vector<std::pair<std::string, AccuracyOptions>> roomConditions(const AccuracyOptions& base)
{
  std::vector<std::pair<std::string, AccuracyOptions>> c;
  const auto add = [&](const std::string& name, const std::function<void(AccuracyOptions&)>& change)
  {
    AccuracyOptions o = base;
    change(o);
    c.emplace_back(name, o);
  };
  add("clean", [](AccuracyOptions&) {});
  add("warm_cast", [](AccuracyOptions& o) { o.render.channel_gain = {1.15, 1.0, 0.8}; });
  add("cool_cast", [](AccuracyOptions& o) { o.render.channel_gain = {0.85, 1.0, 1.2}; });
  add("ball_hidden", [](AccuracyOptions& o) { o.render.hidden_balls = 1; });
  add("pole", [](AccuracyOptions& o) { o.render.poles = 1; });
  add("distractors", [](AccuracyOptions& o) { o.render.distractors = 4; });
  add("motion_blur", [](AccuracyOptions& o) { o.render.motion_blur_px = 9.0; });
  add("far",
      [](AccuracyOptions& o)
      {
        o.z_min = 1.4;
        o.z_max = 2.0;
      });
  add("near",
      [](AccuracyOptions& o)
      {
        o.z_min = 0.32;
        o.z_max = 0.45;
        o.margin_radii = -0.5;
      });
  add("dim_noise",
      [](AccuracyOptions& o)
      {
        o.render.light_level = 0.6;
        o.render.noise_sigma = 8.0;
      });
  add("glossy_jpeg",
      [](AccuracyOptions& o)
      {
        o.render.specular = 0.6;
        o.render.noise_sigma = 3.0;
        o.render.jpeg_quality = 85;
      });
  return c;
}

std::vector<std::pair<std::string, AccuracyOptions>> photoConditions(const AccuracyOptions& base)
{
  std::vector<std::pair<std::string, AccuracyOptions>> c;
  for (const char* bg : {"photo_wall", "photo_card", "photo_same_hue", "photo_dim"})
  {
    AccuracyOptions o = base;
    o.povray_background = bg;
    c.emplace_back(bg, o);
  }
  AccuracyOptions none = base;
  none.povray_background = "photo_card";
  none.marker = false;
  c.emplace_back("photo_no_marker", none);
  return c;
}

namespace
{
// The report's figures over its frames: success, medians, bias, spread and NEES of the successful ones.
void summarize(AccuracyReport& rep, int pairs, bool marker)
{
  std::vector<double> te, re, ms;
  int ok = 0;
  for (const FrameError& f : rep.frames)
  {
    if (marker)
    {
      te.push_back(f.translation_m);
      re.push_back(f.rotation_deg);
    }
    ms.push_back(f.ms);
    ok += f.success;
    rep.valid_but_wrong += f.valid && !f.success;
  }
  rep.success_rate = pairs > 0 ? static_cast<double>(ok) / pairs : 0.0;
  rep.median_translation_m = median(te);
  rep.median_rotation_deg = median(re);
  rep.median_ms = median(ms);
  rep.p90_translation_m = percentile(te, 0.9);
  rep.p90_rotation_deg = percentile(re, 0.9);
  if (ok == 0 || !marker)
  {
    return;
  }
  for (const FrameError& f : rep.frames)
  {
    rep.mean_error_m += f.success ? f.error_m : Eigen::Vector3d::Zero();
  }
  rep.mean_error_m /= ok;
  for (const FrameError& f : rep.frames)
  {
    if (f.success)
    {
      rep.spread_m += (f.error_m - rep.mean_error_m).cwiseAbs2();
      rep.nees_position_mean += f.nees_position / ok;
      rep.nees_rotation_mean += f.nees_rotation / ok;
      rep.nees_position_above95 += (f.nees_position > kNees95Bound3 ? 1.0 : 0.0) / ok;
      rep.nees_rotation_above95 += (f.nees_rotation > kNees95Bound3 ? 1.0 : 0.0) / ok;
    }
  }
  rep.spread_m = (rep.spread_m / ok).cwiseSqrt();
}

// The photo conditions: POV-Ray's frames through noise and JPEG, scored as measureAccuracy scores rendered ones.
AccuracyReport measureOnScenes(const ObjectModel& model, const EstimatorParams& params, const AccuracyOptions& o)
{
  const SceneSet set = povraySceneSet(o.povray_script.empty() ? povrayScript() : o.povray_script,
                                      o.povray_cache.empty() ? defaultSceneCache() : o.povray_cache, "random", o.pairs,
                                      static_cast<int>(o.seed), "", o.povray_background, o.marker);
  const std::unique_ptr<PoseEstimator> est = makePoseEstimator(model, set.rig, params);
  std::mt19937_64 rng(o.seed);
  AccuracyReport rep;
  for (std::size_t i = 0; i < set.left.size(); ++i)
  {
    const cv::Mat l = degradeFrame(set.left[i], rng, 2.0, 90), r = degradeFrame(set.right[i], rng, 2.0, 90);
    est->reset();
    const PoseEstimate e = est->estimate(l, r, PixelOrder::BGR);
    FrameError f = compareToTruth(e, set.truth[i], o);
    f.fitness = e.fitness;
    if (!o.marker)
    {
      f.success = !e.valid;  // nothing to find: a refusal is right, any valid pose wrong
      f.truth_fitness = 0.0;
    }
    else
    {
      const LabelImage labels[2] = {classify(l, PixelOrder::BGR, model.colors),
                                    classify(r, PixelOrder::BGR, model.colors)};
      f.truth_fitness = fitnessFromCounts(countPose(est->setup(), labels, set.truth[i]));
    }
    if (o.on_pair)
    {
      o.on_pair({static_cast<int>(i), &set.rig, l, r, set.truth[i], &e, &f});
    }
    rep.frames.push_back(f);
  }
  summarize(rep, static_cast<int>(set.left.size()), o.marker);
  return rep;
}
// The fastest of `runs` calls of f (each returning a frame's ms): one run's time swings with what the renderer left
// in the caches and with whichever estimator ran first.
template <typename F>
double fastestMs(int runs, F f)
{
  double best = f();
  for (int k = 1; k < runs; ++k)
  {
    best = std::min(best, f());
  }
  return best;
}

}  // namespace

AccuracyReport measureAccuracy(const ObjectModel& model, const EstimatorParams& params, const AccuracyOptions& o)
{
  if (!o.povray_background.empty())
  {
    return measureOnScenes(model, params, o);
  }
  const ObjectModel& scene = o.scene_model ? *o.scene_model : model;
  StereoRenderer renderer(scene, o.render);
  if (o.input != "raw" && o.input != "rectified")
  {
    throw ConfigError("accuracy input must be raw or rectified, got '" + o.input + "'");
  }
  const bool raw = o.input == "raw";
  const bool rectify = o.render.calibrated_rig && !raw;
  const StereoRig rig = raw ? StereoRig::raw(renderer.left(), renderer.right())
                            : (o.render.calibrated_rig ? renderer.rectifiedRig() : renderer.rig());
  const std::unique_ptr<PoseEstimator> est = makePoseEstimator(model, rig, params);
  // Poses come from the ideal pair of the same size, focal length and baseline, so that every rig sees the
  // same poses for a seed and their errors compare frame by frame.
  RenderOptions ideal = o.render;
  ideal.calibrated_rig = false;
  const StereoRenderer poser(scene, ideal);
  PoseEstimator& estimator = *est;
  std::mt19937_64 rng(o.seed);
  AccuracyReport rep;
  double centre_px2 = 0.0, centre_z2 = 0.0;
  for (int i = 0; i < o.pairs; ++i)
  {
    const Pose truth = poser.randomPose(rng, o.z_min, o.z_max, o.max_angle_deg, o.margin_radii);
    cv::Mat l, r;
    renderer.render(truth, renderer.randomExtras(truth, rng), o.seed * 1000 + i, &l, &r);
    if (rectify)
    {
      renderer.rectify(cv::Mat(l), cv::Mat(r), &l, &r);
    }
    estimator.reset();
    const PoseEstimate e = estimator.estimate(l, r, PixelOrder::BGR);
    FrameError f = compareToTruth(e, truth, o);
    f.fitness = e.fitness;
    StereoFrame frame;  // as the estimator measures it: edges off the colour images
    frame.images[0] = l;
    frame.images[1] = r;
    frame.labels = StereoLabels(classify(l, PixelOrder::BGR, model.colors), classify(r, PixelOrder::BGR, model.colors));
    const LabelImage labels[2] = {frame.labels.left, frame.labels.right};
    // The truth in the search frame (the rectified frame for rectified input).
    const Pose search_truth = rig.fromCameraFrame(truth);
    f.truth_fitness = fitnessFromCounts(countPose(estimator.setup(), labels, search_truth));
    for (const SphereMeasurement& m : measureSpheres(estimator.setup(), frame, search_truth, params.refine))
    {
      for (int cam = 0; cam < 2; ++cam)
      {
        const Eigen::Vector2d err = m.uv[cam] - rig.project(cam, search_truth.apply(m.center));
        centre_px2 += err.squaredNorm();
        centre_z2 += err.cwiseQuotient(m.sigma_px[cam]).squaredNorm();
        rep.centres_measured += 2;
      }
    }
    if (o.on_pair)
    {
      o.on_pair({i, &rig, l, r, truth, &e, &f});
    }
    rep.frames.push_back(f);
  }
  if (rep.centres_measured > 0)
  {
    rep.centre_rms_px = std::sqrt(centre_px2 / rep.centres_measured);
    rep.centre_normalized_rms = std::sqrt(centre_z2 / rep.centres_measured);
  }
  summarize(rep, o.pairs, true);
  return rep;
}

MultiAccuracyReport measureMultiAccuracy(const std::vector<ObjectModel>& models, const EstimatorParams& params,
                                         const AccuracyOptions& o)
{
  if (models.size() < 2 || o.render.calibrated_rig || !o.povray_background.empty())
  {
    throw ConfigError("measureMultiAccuracy: two models or more, on the ideal rig's rendered scenes");
  }
  StereoRenderer renderer(models[0], o.render);
  const StereoRig& rig = renderer.rig();
  EstimatorParams tracking = params;
  tracking.tracking.enabled = true;
  const auto build = [&](const EstimatorParams& p)
  {
    std::vector<std::unique_ptr<PoseEstimator>> each;
    for (const ObjectModel& m : models)
    {
      each.push_back(makePoseEstimator(m, rig, p));
    }
    return each;
  };
  std::vector<std::unique_ptr<PoseEstimator>> alone = build(params), alone_tracking = build(tracking);
  MultiPoseEstimator together(build(params)), together_tracking(build(tracking));
  MultiAccuracyReport rep;
  rep.alone.resize(models.size());
  rep.together.resize(models.size());
  for (const ObjectModel& m : models)
  {
    rep.models.push_back(m.frame_id);
  }
  std::vector<double> alone_cold, together_cold, alone_tracked, together_tracked, extra_cold, extra_tracked;
  std::vector<double> alone_classify, together_classify;
  std::vector<std::vector<double>> together_search(models.size()), together_refine(models.size());
  std::mt19937_64 rng(o.seed);
  for (int i = 0; i < o.pairs; ++i)
  {
    const std::vector<Pose> truth =
        renderer.randomApartPoses(models, rng, o.z_min, o.z_max, o.max_angle_deg, o.margin_radii);
    renderer.setModel(sceneModel(models, truth));
    cv::Mat l, r;
    renderer.render(Pose(), renderer.randomExtras(Pose(), rng), o.seed * 1000 + i, &l, &r);
    // Costs are each frame's fastest of kCostRuns runs of it (reset before each cold run).
    constexpr int kCostRuns = 3;
    together.reset();
    const std::vector<PoseEstimate> all = together.estimate(l, r, PixelOrder::BGR);
    together_cold.push_back(
        std::min(all[0].timing.total_ms, fastestMs(kCostRuns - 1,
                                                   [&]
                                                   {
                                                     together.reset();
                                                     return together.estimate(l, r, PixelOrder::BGR)[0].timing.total_ms;
                                                   })));
    together_classify.push_back(all[0].timing.classify_ms);
    double others_cold = 0.0;
    for (std::size_t m = 0; m < models.size(); ++m)
    {
      together_search[m].push_back(all[m].timing.search_ms);
      together_refine[m].push_back(all[m].timing.refine_ms);
      alone[m]->reset();
      const PoseEstimate e = alone[m]->estimate(l, r, PixelOrder::BGR);
      if (m == 0)
      {
        alone_classify.push_back(e.timing.classify_ms);
      }
      const double ms =
          std::min(e.timing.total_ms, fastestMs(kCostRuns - 1,
                                                [&]
                                                {
                                                  alone[m]->reset();
                                                  return alone[m]->estimate(l, r, PixelOrder::BGR).timing.total_ms;
                                                }));
      (m == 0 ? alone_cold.emplace_back() : others_cold) += ms;
      rep.alone[m].frames.push_back(compareToTruth(e, truth[m], o));
      rep.together[m].frames.push_back(compareToTruth(all[m], truth[m], o));
    }
    // Any two valid poses: no ball of one within a radius of a ball of the other in either image.
    bool twice = false;
    for (std::size_t a = 0; a < models.size(); ++a)
    {
      for (std::size_t b = a + 1; b < models.size(); ++b)
      {
        for (const Sphere& sa : models[a].spheres)
        {
          for (const Sphere& sb : models[b].spheres)
          {
            for (int cam = 0; cam < 2 && all[a].valid && all[b].valid; ++cam)
            {
              Eigen::Vector2d ua, ub;
              double ra = 0.0, rb = 0.0, unused = 0.0;
              if (rig.projectSphere(cam, all[a].search_pose.apply(sa.center), sa.radius, &ua, &ra, &unused) &&
                  rig.projectSphere(cam, all[b].search_pose.apply(sb.center), sb.radius, &ub, &rb, &unused))
              {
                twice = twice || (ua - ub).norm() < 0.5 * (ra + rb);
              }
            }
          }
        }
      }
    }
    rep.claimed_twice += twice;
    extra_cold.push_back(others_cold > 0.0 ? (together_cold.back() - alone_cold.back()) / others_cold : 0.0);
    // Tracked cost: a cold frame, then the same frame again on the track.
    together_tracking.reset();
    together_tracking.estimate(l, r, PixelOrder::BGR);
    together_tracked.push_back(
        fastestMs(kCostRuns, [&] { return together_tracking.estimate(l, r, PixelOrder::BGR)[0].timing.total_ms; }));
    double others_tracked = 0.0;
    for (std::size_t m = 0; m < models.size(); ++m)
    {
      alone_tracking[m]->reset();
      alone_tracking[m]->estimate(l, r, PixelOrder::BGR);
      const double ms =
          fastestMs(kCostRuns, [&] { return alone_tracking[m]->estimate(l, r, PixelOrder::BGR).timing.total_ms; });
      (m == 0 ? alone_tracked.emplace_back() : others_tracked) += ms;
    }
    extra_tracked.push_back(others_tracked > 0.0 ? (together_tracked.back() - alone_tracked.back()) / others_tracked
                                                 : 0.0);
  }
  for (std::size_t m = 0; m < models.size(); ++m)
  {
    summarize(rep.alone[m], o.pairs, true);
    summarize(rep.together[m], o.pairs, true);
  }
  rep.alone_cold_ms = median(alone_cold);
  rep.together_cold_ms = median(together_cold);
  rep.alone_tracked_ms = median(alone_tracked);
  rep.together_tracked_ms = median(together_tracked);
  rep.alone_classify_ms = median(alone_classify);
  rep.together_classify_ms = median(together_classify);
  for (std::size_t m = 0; m < models.size(); ++m)
  {
    rep.together_search_ms.push_back(median(together_search[m]));
    rep.together_refine_ms.push_back(median(together_refine[m]));
  }
  rep.extra_cold = median(extra_cold);
  rep.extra_tracked = median(extra_tracked);
  return rep;
}

void CapturedPairs::operator()(const AccuracyPair& p)
{
  if (!rig)
  {
    rig.emplace(*p.rig);
  }
  pairs.emplace_back(p.left.clone(), p.right.clone());
}

PairedTiming timeAgainst(const ObjectModel& model, const EstimatorParams& params, const AccuracyOptions& row,
                         const AccuracyOptions& other, int runs)
{
  CapturedPairs a, b;
  AccuracyOptions ro = row, oo = other;
  ro.on_pair = std::ref(a);
  oo.on_pair = std::ref(b);
  measureAccuracy(model, params, ro);
  measureAccuracy(model, params, oo);
  return timePairs(model, params, a, b, runs);
}

PairedTiming timePairs(const ObjectModel& model, const EstimatorParams& params, const CapturedPairs& a,
                       const CapturedPairs& b, int runs)
{
  if (runs < 1)
  {
    throw ConfigError("paired timing needs at least one run, got " + std::to_string(runs));
  }
  if (a.pairs.empty() || b.pairs.empty())
  {
    return {};
  }
  const std::unique_ptr<PoseEstimator> ea = makePoseEstimator(model, *a.rig, params),
                                       eb = makePoseEstimator(model, *b.rig, params);
  const auto ms = [](PoseEstimator& e, const std::pair<cv::Mat, cv::Mat>& p)
  {
    e.reset();
    return e.estimate(p.first, p.second, PixelOrder::BGR).timing.total_ms;
  };
  std::vector<double> ta(a.pairs.size(), std::numeric_limits<double>::infinity()), tb(b.pairs.size(), ta.front());
  // Pass by pass, each row's pairs one after another as a camera's frames come (pair by pair, each frame found
  // the caches full of the other row's, and both rows ran about 30 % slower).
  for (int k = 0; k < runs; ++k)
  {
    for (std::size_t i = 0; i < ta.size(); ++i)
    {
      ta[i] = std::min(ta[i], ms(*ea, a.pairs[i]));
    }
    for (std::size_t i = 0; i < tb.size(); ++i)
    {
      tb[i] = std::min(tb[i], ms(*eb, b.pairs[i]));
    }
  }
  PairedTiming t;
  t.row_ms = median(ta);
  t.other_ms = median(tb);
  t.ratio = t.other_ms > 0.0 ? t.row_ms / t.other_ms : 0.0;
  return t;
}

}  // namespace stereo_ga_pose
