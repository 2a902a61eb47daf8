#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/blob_seeds.h"
#include "stereo_ga_pose/core/pose_estimator.h"
#include "stereo_ga_pose/core/refinement.h"
#include "stereo_ga_pose/render/accuracy.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
Pose makePose(double x, double y, double z, double ax, double ay, double az, double deg)
{
  Pose p;
  p.t = Eigen::Vector3d(x, y, z);
  p.q = Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d(ax, ay, az).normalized()));
  return p;
}

// Every sphere measured exactly where `truth` projects it, with the same sigma in both axes of both images.
std::vector<SphereMeasurement> exactMeasurements(const ObjectModel& model, const EvaluationSetup& setup,
                                                 const Pose& truth, const Eigen::Vector2d& sigma_px)
{
  std::vector<SphereMeasurement> m;
  for (std::size_t k = 0; k < model.spheres.size(); ++k)
  {
    SphereMeasurement sm;
    sm.sphere = static_cast<int>(k);
    sm.center = model.spheres[k].center;
    for (int cam = 0; cam < 2; ++cam)
    {
      sm.uv[cam] = setup.rig.project(cam, truth.apply(sm.center));
      sm.sigma_px[cam] = sigma_px;
    }
    m.push_back(sm);
  }
  return m;
}
// Cards of their own colour on the background plane, just behind the default marker's balls `balls` at `truth`,
// each 3.5 mm to the side of where the ball's ray from the left camera meets the plane: most of its rings in both
// views read its colour, so its blob merges with the card.
SceneExtras cardsBehind(const ObjectModel& model, const Pose& truth, const RenderOptions& ro,
                        const std::vector<std::size_t>& balls)
{
  const double hues[] = {0.0, 120.0, 228.0, 55.0};  // the default marker's red, green, blue and yellow
  SceneExtras cards;
  for (const std::size_t k : balls)
  {
    const Eigen::Vector3d c = truth.apply(model.spheres[k].center);
    const double s = ro.background_depth_m / c.z();
    cards.distractors.push_back(
        {Eigen::Vector3d(s * c.x() + 0.0035, s * c.y(), ro.background_depth_m), 0.036, hues[k]});
  }
  return cards;
}
}  // namespace

// Tolerances: 3 mm and 2 degrees at 0.5-1.0 m (the defaults reach about 0.5 mm and 0.5 degree median).
TEST(PoseRecovery, SeveralPosesWithTheDefaults)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const auto estp = makePoseEstimator(model, renderer.rig(), unbudgeted());
  PoseEstimator& est = *estp;
  const Pose poses[] = {makePose(0.0, 0.0, 0.6, 1, 0, 0, 0), makePose(0.1, -0.05, 0.9, 0, 1, 0, 30),
                        makePose(-0.15, 0.08, 0.75, 1, 1, 0, 40), makePose(0.05, 0.1, 0.5, 0, 0, 1, 90),
                        makePose(-0.05, -0.1, 1.0, 1, -1, 1, 35)};
  int i = 0;
  for (const Pose& truth : poses)
  {
    cv::Mat l, r;
    renderer.render(truth, SceneExtras(), i++, &l, &r);
    est.reset();
    const PoseEstimate e = est.estimate(l, r, PixelOrder::BGR);
    EXPECT_TRUE(e.valid) << "pose " << i;
    EXPECT_LT((e.pose.t - truth.t).norm(), 0.003) << "pose " << i;
    EXPECT_LT(degBetween(e.pose, truth), 2.0) << "pose " << i;
    EXPECT_GT(e.fitness, 0.4);
    EXPECT_EQ(e.backend, "cpu");
    EXPECT_TRUE(e.generations > 0 || e.stop == StopReason::Seed) << stopReasonName(e.stop);
    EXPECT_GE(e.timing.total_ms, e.timing.search_ms);
    // The covariance is a real estimate: positive definite, depth less certain than lateral position, not absurd.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(e.covariance);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
    EXPECT_GT(e.covariance(2, 2), e.covariance(0, 0)) << "depth is less certain than lateral position";
    EXPECT_LT(std::sqrt(e.covariance(2, 2)), 0.05);
  }
}

// search.seed_stop: on a clean frame the best blob pose, refined, explains the image, so no GA runs, and its pose is
// the one the GA would report (both are refined on the same blobs). A hidden ball leaves the judgement to the GA,
// and the paper preset never stops there.
TEST(SeedStop, ACleanFrameNeedsNoGaAPartialOneDoes)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const Pose truth = makePose(0.03, -0.02, 0.7, 1, 1, 0, 25);
  cv::Mat l, r;
  renderer.render(truth, SceneExtras(), 3, &l, &r);
  const auto seeded = makePoseEstimator(model, renderer.rig(), unbudgeted());
  const PoseEstimate e = seeded->estimate(l, r, PixelOrder::BGR);
  ASSERT_TRUE(e.valid);
  EXPECT_EQ(e.stop, StopReason::Seed) << stopReasonName(e.stop);
  EXPECT_STREQ(stopReasonName(e.stop), "seed");
  EXPECT_EQ(e.attempts, 0);
  EXPECT_EQ(e.generations, 0);
  EXPECT_TRUE(e.from_blobs);
  EXPECT_TRUE(e.refined);
  EXPECT_EQ(e.spheres_refined, 4);
  EXPECT_GE(e.fitness, EstimatorParams().ga.stop_fitness);
  EXPECT_LT((e.pose.t - truth.t).norm(), 0.002);
  EXPECT_LT(degBetween(e.pose, truth), 1.0);
  EXPECT_GT(e.covariance(2, 2), 0.0);  // from the fit's measurements, though no population exists

  EstimatorParams off = unbudgeted();
  off.seed_stop = false;
  const auto ga = makePoseEstimator(model, renderer.rig(), off);
  const PoseEstimate g = ga->estimate(l, r, PixelOrder::BGR);
  ASSERT_TRUE(g.valid);
  EXPECT_NE(g.stop, StopReason::Seed);
  EXPECT_GE(g.attempts, 1);
  EXPECT_GT(g.generations, 0);
  EXPECT_LT((g.pose.t - e.pose.t).norm(), 0.001) << "the seed stop reports what the GA would";

  // One ball behind a box: the fit cannot keep every sphere, so the GA judges (the occlusion rule may still make
  // the pose valid).
  SceneExtras hidden;
  const Eigen::Vector3d c = truth.apply(model.spheres[1].center);
  const double z = c.z() - 0.04, k = z / c.z(), rad = model.spheres[1].radius;
  const double xl = c.x() * k, xr = 0.1 + (c.x() - 0.1) * k;
  hidden.occluders.push_back(
      {z, std::min(xl, xr) - 1.4 * rad, std::max(xl, xr) + 1.4 * rad, c.y() * k - 1.4 * rad, c.y() * k + 1.4 * rad});
  renderer.render(truth, hidden, 4, &l, &r);
  seeded->reset();
  const PoseEstimate h = seeded->estimate(l, r, PixelOrder::BGR);
  EXPECT_NE(h.stop, StopReason::Seed) << "a hidden ball is partial evidence";
  EXPECT_GE(h.attempts, 1);

  const auto paper = makePoseEstimator(model, renderer.rig(), EstimatorParams::paperPreset());
  renderer.render(truth, SceneExtras(), 3, &l, &r);
  EXPECT_NE(paper->estimate(l, r, PixelOrder::BGR).stop, StopReason::Seed);
}

// The blobs' poses: on frames with a pole across two balls and same-hue distractors, one of the seeds is near
// the truth (measured: all 12 within 3.1 mm and 5.4 degrees; the GA then has it in its first population);
// without the marker's colours there is none.
TEST(BlobSeeds, APoseNearTheTruthDespiteAPoleAndDistractors)
{
  const ObjectModel model = defaultModel();
  RenderOptions ro;
  ro.poles = 1;
  ro.distractors = 3;
  StereoRenderer renderer(model, ro);
  const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  const LabelClassifier classifier(model.colors);
  std::mt19937_64 rng(5);
  const int frames = testShort() ? 3 : 12;  // the sanitizer job: the same path on fewer frames
  int near = 0;
  for (int i = 0; i < frames; ++i)
  {
    const Pose truth = renderer.randomPose(rng, 0.5, 1.0, 45.0);
    cv::Mat l, r;
    renderer.render(truth, renderer.randomExtras(truth, rng), static_cast<std::uint64_t>(i), &l, &r);
    const LabelImage labels[2] = {classifier.classify(l, PixelOrder::BGR), classifier.classify(r, PixelOrder::BGR)};
    const std::vector<Pose> seeds = blobSeeds(setup, labels, BlobSeedOptions());
    EXPECT_LE(seeds.size(), 8u);
    double best_mm = 1e9, best_deg = 1e9;
    for (const Pose& s : seeds)
    {
      EXPECT_TRUE(s.t.allFinite() && std::abs(s.q.norm() - 1.0) < 1e-9);
      if ((s.t - truth.t).norm() * 1e3 < best_mm)
      {
        best_mm = (s.t - truth.t).norm() * 1e3;
        best_deg = degBetween(s, truth);
      }
    }
    near += best_mm < 10.0 && best_deg < 10.0 ? 1 : 0;
  }
  EXPECT_GE(near, frames - 1) << "frames with a seed within 10 mm and 10 degrees of the truth";

  // No marker: nothing to seed from; max_seeds 0: none asked for.
  cv::Mat l(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)), r = l.clone();
  const LabelImage empty[2] = {classifier.classify(l, PixelOrder::BGR), classifier.classify(r, PixelOrder::BGR)};
  EXPECT_TRUE(blobSeeds(setup, empty, BlobSeedOptions()).empty());
  BlobSeedOptions none;
  none.max_seeds = 0;
  cv::Mat a, b;
  renderer.render(renderer.randomPose(rng, 0.5, 1.0, 45.0), SceneExtras(), 1, &a, &b);
  const LabelImage full[2] = {classifier.classify(a, PixelOrder::BGR), classifier.classify(b, PixelOrder::BGR)};
  EXPECT_TRUE(blobSeeds(setup, full, none).empty());
  EXPECT_FALSE(blobSeeds(setup, full, BlobSeedOptions()).empty());
}

TEST(PoseRecovery, RandomPosesMeetTheTarget)
{
  AccuracyOptions o;  // 30 pairs, 0.5-1.0 m, up to 45 degrees, 640x480, f = 600 px, baseline 0.1 m
  o.pairs = testShort() ? 4 : o.pairs;
  const AccuracyReport r = measureAccuracy(defaultModel(), unbudgeted(), o);
  EXPECT_GE(r.success_rate, testShort() ? 0.75 : 0.9);
  EXPECT_LE(r.median_translation_m, 0.002);
  EXPECT_LE(r.median_rotation_deg, 1.0);
}

// A row measured once is timed from its captured pairs: each pair a copy of what the estimator was given, through
// the row's rig; timePairs times two such rows in turn and refuses fewer than one run.
TEST(AccuracyCapture, APairedTimingNeedsNoSecondMeasurement)
{
  AccuracyOptions o;
  o.pairs = 3;
  CapturedPairs a, b;
  std::vector<cv::Mat> seen;
  o.on_pair = [&](const AccuracyPair& p)
  {
    a(p);
    seen.push_back(p.left);
  };
  measureAccuracy(defaultModel(), unbudgeted(), o);
  ASSERT_EQ(a.pairs.size(), 3u);
  ASSERT_TRUE(a.rig.has_value());
  for (std::size_t i = 0; i < a.pairs.size(); ++i)
  {
    EXPECT_EQ(cv::norm(a.pairs[i].first, seen[i], cv::NORM_INF), 0.0);
    EXPECT_NE(a.pairs[i].first.data, seen[i].data);  // a copy, not a view of the tool's buffer
  }
  EXPECT_THROW(timePairs(defaultModel(), unbudgeted(), a, a, 0), ConfigError);
  const PairedTiming none = timePairs(defaultModel(), unbudgeted(), a, b);
  EXPECT_EQ(none.ratio, 0.0);
  const PairedTiming t = timePairs(defaultModel(), unbudgeted(), a, a, 1);
  EXPECT_GT(t.row_ms, 0.0);
  EXPECT_GT(t.other_ms, 0.0);
  EXPECT_DOUBLE_EQ(t.ratio, t.row_ms / t.other_ms);
}

// Occluded spheres, and clutter combined with dim light, are known weak points (docs/accuracy.md).
TEST(PoseRecovery, SameHueDistractors)
{
  AccuracyOptions o;
  o.pairs = testShort() ? 2 : 10;
  o.seed = 3;
  o.render.distractors = 3;
  const AccuracyReport r = measureAccuracy(defaultModel(), unbudgeted(), o);
  EXPECT_GE(r.success_rate, testShort() ? 0.0 : 0.9);
  for (const auto& f : r.frames)
  {
    EXPECT_TRUE(!f.valid || f.fitness >= EstimatorParams().min_fitness);
  }
}

TEST(PoseRecovery, DimLightAndNoise)
{
  AccuracyOptions o;
  o.pairs = testShort() ? 2 : 10;
  o.seed = 3;
  o.render.light_level = 0.6;
  o.render.noise_sigma = 4.0;
  const AccuracyReport r = measureAccuracy(defaultModel(), unbudgeted(), o);
  EXPECT_GE(r.success_rate, testShort() ? 0.0 : 0.7);  // measured 7 of 10 here; clean scenes reach 95 % and more
}

TEST(PoseRecovery, NothingToSeeIsNotValid)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  // Unbudgeted: the budget cuts inside the first attempt too, and a sanitizer build is slow enough to reach it.
  const auto estp = makePoseEstimator(model, renderer.rig(), unbudgeted());
  PoseEstimator& est = *estp;
  Pose away;
  away.t = Eigen::Vector3d(0, 0, -1.0);  // behind the camera: only background is rendered
  cv::Mat l, r;
  renderer.render(away, SceneExtras(), 1, &l, &r);
  const PoseEstimate e = est.estimate(l, r, PixelOrder::BGR);
  EXPECT_FALSE(e.valid);
  EXPECT_LT(e.fitness, EstimatorParams().min_fitness);
  EXPECT_TRUE(e.pose.t.allFinite());
  // No marker colour in view: no pose can reach min_fitness, so the search does not restart.
  EXPECT_EQ(e.generations, EstimatorParams().ga.generations);
}

// ga.max_frame_ms on a clock that advances 0.1 ms per reading, so the budget cuts the same way on any machine:
// the search reads it at each attempt's start and end and before each generation, so a 60-generation attempt
// "costs" about 6 ms.
TEST(PoseEstimator, FrameBudgetBoundsAFrameWithoutTheMarker)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  // Only same-hue discs on the background, no marker: the colours are in view, so the fitness bound allows
  // restarts, and without a budget every attempt runs.
  Pose away;
  away.t = Eigen::Vector3d(0, 0, -1.0);
  Pose centre;
  centre.t = Eigen::Vector3d(0, 0, 0.8);
  SceneExtras extras;
  const double hues[] = {0.0, 120.0, 228.0, 55.0};
  for (int i = 0; i < 4; ++i)
  {
    extras.distractors.push_back({Eigen::Vector3d(-0.3 + 0.2 * i, 0.1 * (i % 2), 2.4), 0.03, hues[i]});
  }
  cv::Mat l, r;
  renderer.render(away, extras, 1, &l, &r);
  // At the defaults the discs give no blob pose (they pair at 2.4 m, past search.z_range): one attempt and no
  // restart, whatever the budget.
  const auto defaults = makePoseEstimator(model, renderer.rig(), unbudgeted());
  const PoseEstimate none = defaults->estimate(l, r, PixelOrder::BGR);
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.stop, StopReason::NoBlobs) << stopReasonName(none.stop);
  EXPECT_STREQ(stopReasonName(none.stop), "no_blobs");
  EXPECT_EQ(none.seeds, 0);
  EXPECT_EQ(none.attempts, 1);
  // Without the blob scan (the paper's random start) the restarts run, so the budget has work to cut.
  EstimatorParams params = unbudgeted();
  params.ga.max_frame_ms = 0.0;
  params.blob_seeds = 0;
  const auto unbounded = makePoseEstimator(model, renderer.rig(), params);
  const PoseEstimate all = unbounded->estimate(l, r, PixelOrder::BGR);
  EXPECT_FALSE(all.valid);
  ASSERT_EQ(all.stop, StopReason::Restarts) << stopReasonName(all.stop);
  EXPECT_EQ(all.attempts, params.ga.max_restarts + 1);

  params.ga.max_frame_ms = 20.0;
  const auto budgeted = makePoseEstimator(model, renderer.rig(), params);
  double now = 0.0;
  budgeted->setClock([&now] { return (now += 0.1) - 0.1; });
  const PoseEstimate cut = budgeted->estimate(l, r, PixelOrder::BGR);
  // Whole attempts of about 6 ms until the next would end past 20 ms: three of the seven.
  EXPECT_EQ(cut.attempts, 3);
  EXPECT_EQ(cut.stop, StopReason::Budget) << stopReasonName(cut.stop);
  EXPECT_EQ(cut.generations, 3 * params.ga.generations);
  EXPECT_FALSE(cut.valid);
  EXPECT_TRUE(cut.pose.t.allFinite());
  EXPECT_LE(cut.fitness, all.fitness);  // the unbudgeted search's first three attempts

  // The budget holds inside an attempt: 10000 generations (the schema allows them) end at the budget, with
  // the best found so far; one more generation at most runs past it.
  EstimatorParams huge = params;
  huge.ga.generations = 10000;
  const auto runaway = makePoseEstimator(model, renderer.rig(), huge);
  now = 0.0;
  runaway->setClock([&now] { return (now += 0.1) - 0.1; });
  const PoseEstimate inside = runaway->estimate(l, r, PixelOrder::BGR);
  EXPECT_EQ(inside.attempts, 1);
  EXPECT_EQ(inside.stop, StopReason::Budget) << stopReasonName(inside.stop);
  EXPECT_GT(inside.generations, 100);
  EXPECT_LT(inside.generations, 200);  // 20 ms at 0.1 ms a generation
  EXPECT_LE(now, huge.ga.max_frame_ms + 1.0);
  EXPECT_TRUE(inside.pose.t.allFinite());

  // A tracked frame too (tracking.generations up to 1000).
  renderer.render(centre, SceneExtras(), 2, &l, &r);
  EstimatorParams tracked = params;
  tracked.tracking.enabled = true;
  tracked.tracking.generations = 1000;
  tracked.ga.max_frame_ms = 0.0;
  const auto tracker = makePoseEstimator(model, renderer.rig(), tracked);
  ASSERT_TRUE(tracker->estimate(l, r, PixelOrder::BGR).valid);  // the cold frame, unbudgeted
  tracker->setFrameBudget(20.0);
  now = 0.0;
  tracker->setClock([&now] { return (now += 0.1) - 0.1; });
  const PoseEstimate follow = tracker->estimate(l, r, PixelOrder::BGR);
  EXPECT_TRUE(follow.tracked);
  EXPECT_EQ(follow.stop, StopReason::Budget) << stopReasonName(follow.stop);
  EXPECT_LT(follow.generations, 250);
  EXPECT_TRUE(follow.valid);

  // A found marker stops at its blob pose (search.seed_stop) or at ga.stop_fitness; a live change of the budget
  // (here: none) applies.
  renderer.render(centre, SceneExtras(), 2, &l, &r);
  budgeted->setFrameBudget(0.0);
  budgeted->reset();
  const PoseEstimate found = budgeted->estimate(l, r, PixelOrder::BGR);
  EXPECT_TRUE(found.valid);
  EXPECT_TRUE(found.stop == StopReason::Seed || found.stop == StopReason::StopFitness) << stopReasonName(found.stop);
  EXPECT_LE(found.attempts, params.ga.max_restarts + 1);
  EXPECT_THROW(budgeted->setFrameBudget(-1.0), ConfigError);
}

TEST(PoseEstimator, FitnessBoundCountsTheColoursInView)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const auto estp = makePoseEstimator(model, renderer.rig(), EstimatorParams());
  PoseEstimator& est = *estp;
  LabelImage l, r;
  l.bits = cv::Mat::zeros(480, 640, CV_8UC1);
  r.bits = cv::Mat::zeros(480, 640, CV_8UC1);
  EXPECT_DOUBLE_EQ(fitnessBound(est.setup(), StereoLabels(l, r)), 0.0);
  l.bits.at<std::uint8_t>(100, 100) = 0x01;  // one red pixel on the left: a quarter of the left inner points
  EXPECT_DOUBLE_EQ(fitnessBound(est.setup(), StereoLabels(l, r)), 0.5 * 24.0 / 192.0);
  l.bits.at<std::uint8_t>(479, 639) = 0x0E;  // all four colours on the left, three on the right
  r.bits.at<std::uint8_t>(0, 0) = 0x07;
  EXPECT_DOUBLE_EQ(fitnessBound(est.setup(), StereoLabels(l, r)), 0.5 * (96.0 + 72.0) / 192.0);
  // The bound holds for real frames: the truth's fitness never exceeds it.
  std::mt19937_64 rng(2);
  for (int i = 0; i < 5; ++i)
  {
    const Pose truth = renderer.randomPose(rng, 0.5, 1.0, 45.0);
    cv::Mat a, b;
    renderer.render(truth, SceneExtras(), i, &a, &b);
    const LabelImage lab[2] = {classify(a, PixelOrder::BGR, model.colors), classify(b, PixelOrder::BGR, model.colors)};
    EXPECT_LE(fitnessFromCounts(countPose(est.setup(), lab, truth)),
              fitnessBound(est.setup(), StereoLabels(lab[0], lab[1])));
    EXPECT_GE(fitnessBound(est.setup(), StereoLabels(lab[0], lab[1])),
              est.params().ga.stop_fitness);  // all colours seen: restarts stay
  }
}

TEST(Tracking, FollowsAMovingSequence)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  EstimatorParams params = unbudgeted();
  params.tracking.enabled = true;
  const auto estp = makePoseEstimator(model, renderer.rig(), params);
  PoseEstimator& est = *estp;
  const int frames = testShort() ? 4 : 40;
  const std::vector<Pose> seq = renderer.movingSequence(frames, 30.0, 4);
  int good = 0, tracked = 0;
  for (std::size_t i = 0; i < seq.size(); ++i)
  {
    cv::Mat l, r;
    renderer.render(seq[i], SceneExtras(), i, &l, &r);
    const PoseEstimate e = est.estimate(l, r, PixelOrder::BGR);
    if (i == 0)
    {
      EXPECT_FALSE(e.tracked) << "the first frame is a cold search";
    }
    else
    {
      tracked += e.tracked;
      if (e.tracked)
      {
        EXPECT_EQ(e.generations, params.tracking.generations);
      }
    }
    good += e.valid && (e.pose.t - seq[i].t).norm() < 0.003 && degBetween(e.pose, seq[i]) < 2.0;
  }
  EXPECT_GE(good, frames - 2);
  EXPECT_GE(tracked, frames - 2);
}

TEST(Tracking, RegionOfInterestChangesNothingButTheWork)
{
  // The tracked search with the ROI must give exactly what it gives on fully classified images.
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  EstimatorParams params = unbudgeted();
  params.tracking.enabled = true;
  const auto pw = makePoseEstimator(model, renderer.rig(), params),
             pf = makePoseEstimator(model, renderer.rig(), params);
  PoseEstimator &with_roi = *pw, &full = *pf;
  const LabelClassifier classifier(model.colors);
  const std::vector<Pose> seq = renderer.movingSequence(testShort() ? 4 : 12, 30.0, 6);
  for (std::size_t i = 0; i < seq.size(); ++i)
  {
    cv::Mat l, r;
    renderer.render(seq[i], SceneExtras(), i, &l, &r);
    const PoseEstimate a = with_roi.estimate(l, r, PixelOrder::BGR);
    StereoFrame frame;  // as estimate() gives it: the refinement reads the outlines' edges off the images
    frame.images[0] = l;
    frame.images[1] = r;
    frame.labels = StereoLabels(classifier.classify(l, PixelOrder::BGR), classifier.classify(r, PixelOrder::BGR));
    const PoseEstimate b = full.estimateFrame(frame);
    EXPECT_EQ(a.pose.t, b.pose.t) << "frame " << i;
    EXPECT_EQ(a.fitness, b.fitness) << "frame " << i;
    if (i > 0)
    {
      EXPECT_TRUE(a.tracked);
      EXPECT_LT(a.classified_fraction, 0.5) << "the ROI should be a small part of the images";
    }
  }
}

TEST(Tracking, LostTargetWidensTheSearchAgain)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  EstimatorParams params = unbudgeted();
  params.tracking.enabled = true;
  const auto estp = makePoseEstimator(model, renderer.rig(), params);
  PoseEstimator& est = *estp;
  const Pose a = makePose(0.0, 0.0, 0.7, 0, 1, 0, 20);
  const Pose b = makePose(-0.2, 0.1, 0.9, 1, 0, 0, 30);  // a jump far outside the tracking window
  Pose gone;
  gone.t = Eigen::Vector3d(0, 0, -1);
  cv::Mat l, r;
  renderer.render(a, SceneExtras(), 1, &l, &r);
  EXPECT_TRUE(est.estimate(l, r, PixelOrder::BGR).valid);
  renderer.render(gone, SceneExtras(), 2, &l, &r);
  const PoseEstimate lost = est.estimate(l, r, PixelOrder::BGR);
  EXPECT_TRUE(lost.tracked);
  EXPECT_FALSE(lost.valid);
  renderer.render(b, SceneExtras(), 3, &l, &r);
  const PoseEstimate found = est.estimate(l, r, PixelOrder::BGR);
  EXPECT_FALSE(found.tracked) << "after a loss the next frame searches the whole space";
  EXPECT_TRUE(found.valid);
  EXPECT_LT((found.pose.t - b.t).norm(), 0.003);
}

TEST(PoseEstimator, RejectsBadImages)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const auto estp = makePoseEstimator(model, renderer.rig(), EstimatorParams());
  PoseEstimator& est = *estp;
  const cv::Mat good(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  expectError<InputError>([&] { est.estimate(cv::Mat(), good, PixelOrder::BGR); }, {"left image", "empty"});
  expectError<InputError>([&] { est.estimate(good, cv::Mat(), PixelOrder::BGR); }, {"right image", "empty"});
  expectError<InputError>([&] { est.estimate(good, cv::Mat(240, 320, CV_8UC3), PixelOrder::BGR); },
                          {"right image", "320x240", "640x480"});
  expectError<InputError>([&] { est.estimate(cv::Mat(480, 640, CV_8UC1), good, PixelOrder::BGR); },
                          {"left image", "3 channels"});
}

// The refinement's Gauss-Newton steps stand on this derivative: with measurements at the exact projections of a
// pose, the gradient is zero there, and a small step (dt, dtheta) away, with dtheta a rotation about the parent
// frame's fixed axes (R <- exp(dtheta) R), gives g = H (dt, dtheta) to first order.
TEST(Refinement, ReprojectionDerivativeMatchesTheConvention)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  const Pose truth = makePose(0.05, -0.03, 0.7, 1, 2, 0, 25);
  const std::vector<SphereMeasurement> m = exactMeasurements(model, setup, truth, Eigen::Vector2d(0.1, 0.2));
  const ReprojectionSystem at = reprojectionSystem(setup.rig, m, truth);
  EXPECT_LT(at.chi2, 1e-12);
  EXPECT_LT(at.g.norm(), 1e-3);
  EXPECT_EQ(at.residuals, 16);
  Eigen::Matrix<double, 6, 1> d;
  d << 2e-5, -1e-5, 4e-5, 3e-5, -2e-5, 1e-5;
  Pose moved = truth;
  moved.t += d.head<3>();
  moved.q =
      (Eigen::Quaterniond(Eigen::AngleAxisd(d.tail<3>().norm(), d.tail<3>().normalized())) * truth.q).normalized();
  const ReprojectionSystem off = reprojectionSystem(setup.rig, m, moved);
  const Eigen::Matrix<double, 6, 1> predicted = at.H * d;
  EXPECT_LT((off.g - predicted).norm(), 0.02 * predicted.norm())
      << off.g.transpose() << " vs " << predicted.transpose();
}

// The covariance the estimator reports is honest on renders: the NEES of its errors has the mean a consistent
// 3-D Gaussian gives (3) within sampling (docs/method.md, "Covariance"), clean and with blur. Renders and searches
// are deterministic, so these figures are fixed for a build; the bands hold the measured values with room.
TEST(Refinement, CovarianceIsConsistentOnRenders)
{
  // The short mode renders fewer pairs (the scenes are seeded, so its figures are as repeatable as the full
  // run's) and checks the same things: a few pairs put a wider spread on each mean, not a different one.
  AccuracyOptions o;
  o.pairs = testShort() ? 8 : 20;
  const AccuracyReport clean = measureAccuracy(defaultModel(), unbudgeted(), o);
  ASSERT_GE(clean.success_rate, 0.9);
  EXPECT_LE(clean.median_translation_m, testShort() ? 0.0006 : 0.0004);
  EXPECT_LE(clean.median_rotation_deg, 0.3);
  EXPECT_GT(clean.nees_position_mean, 1.5);
  EXPECT_LT(clean.nees_position_mean, 4.5);
  EXPECT_GT(clean.nees_rotation_mean, 1.5);
  EXPECT_LT(clean.nees_rotation_mean, 5.0);
  EXPECT_LT(clean.centre_normalized_rms, 1.6) << "the blobs' sigmas describe their centres' errors";
  o.render.motion_blur_px = 9.0;
  o.pairs = testShort() ? 6 : 20;
  const AccuracyReport blur = measureAccuracy(defaultModel(), unbudgeted(), o);
  EXPECT_GE(blur.success_rate, 0.9);
  EXPECT_LT(blur.nees_position_mean, 8.0) << "blur widens the covariance through the fit's residuals";
}

// A thin pole across two balls hides more than half of each. Their visible arcs still locate them (the arc fit
// in measureSpheres), the fit keeps all four, and the occlusion rule accepts the pose on that evidence; no pose
// reported valid misses the truth (docs/parameters.md, "occlusion.*" and "refine.enabled").
TEST(Refinement, PoleAcrossTwoBallsIsFoundAndNothingWrongIsValid)
{
  AccuracyOptions o;
  o.pairs = testShort() ? 3 : 12;
  o.render.poles = 1;
  const AccuracyReport pole = measureAccuracy(defaultModel(), unbudgeted(), o);
  EXPECT_EQ(pole.valid_but_wrong, 0);
  EXPECT_LT(pole.centre_normalized_rms, 1.6) << "the arcs' sigmas describe their centres' errors";
  EXPECT_GE(pole.success_rate, 0.7);  // docs/accuracy.md has the pole row
  o.render.poles = 0;
  o.render.hidden_balls = 1;
  const AccuracyReport hidden = measureAccuracy(defaultModel(), unbudgeted(), o);
  EXPECT_EQ(hidden.valid_but_wrong, 0);
}

// A ball half hidden behind a nearer one of the marker (the yellow ball in front of the green): its blob is the
// crescent that shows, whose centroid is pulled off. Refined from a pose a centimetre off, the fit drops the
// sphere whose absence leaves the others fitting best, which need not be the one that misses most with all four,
// and keeps three right ones; at the truth, the hidden ball's outline support counts only the arc that shows.
TEST(Refinement, ABallHalfHiddenByANearerOneKeepsTheFit)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  Pose truth;
  truth.t = Eigen::Vector3d(-0.0696, 0.0522, 0.6983);
  truth.q = Eigen::Quaterniond(0.9595, 0.2253, 0.1638, 0.0427).normalized();
  cv::Mat l, r;
  renderer.render(truth, SceneExtras(), 24, &l, &r);
  const LabelClassifier classifier(model.colors);
  StereoFrame frame;
  frame.images[0] = l;
  frame.images[1] = r;
  frame.labels = StereoLabels(classifier.classify(l, PixelOrder::BGR), classifier.classify(r, PixelOrder::BGR));
  const RefineParams params;
  for (const SphereMeasurement& m : measureSpheres(setup, frame, truth, params))
  {
    EXPECT_GE(std::min(m.outline_support[0], m.outline_support[1]), 0.5) << "sphere " << m.sphere;
  }
  for (const Eigen::Vector3d& off : {Eigen::Vector3d(-0.004, 0.0006, 0.012), Eigen::Vector3d(0.01, 0.0036, -0.0026)})
  {
    Pose start = truth;
    start.t += off;
    const RefineResult fit = refinePose(setup, frame, start, params);
    ASSERT_TRUE(fit.ok) << off.transpose();
    EXPECT_GE(fit.spheres_kept.size(), 3u);
    EXPECT_LT((fit.pose.t - truth.t).norm(), 0.002) << off.transpose();
    EXPECT_LT(degBetween(fit.pose, truth), 1.0) << off.transpose();
  }
}

// Seen along the line through its red and yellow balls at 2 m, the yellow ball hides the red one all but entirely,
// and the three balls in view fit about as well at a pose 9 degrees off, which turns the red ball partly out from
// behind the yellow one (a frame of `accuracy --conditions`' far row gave that pose as valid). There the image shows
// no red: that pose is not valid; at the truth the red ball stays hidden, and a pose that leaves nothing of a
// dropped ball beside a nearer one is not judged by it.
TEST(Refinement, APoseThatTurnsAHiddenBallIntoViewIsNotValid)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  Pose truth, turned;
  truth.t = Eigen::Vector3d(0.62700, 0.25688, 1.98048);
  truth.q = Eigen::Quaterniond(0.949676, -0.033404, -0.307273, 0.050825).normalized();
  turned.t = Eigen::Vector3d(0.62376, 0.25659, 1.98363);
  turned.q = Eigen::Quaterniond(0.922422, -0.024732, -0.382240, 0.049184).normalized();
  cv::Mat l, r;
  renderer.render(truth, SceneExtras(), 42, &l, &r);
  const LabelClassifier classifier(model.colors);
  const LabelImage labels[2] = {classifier.classify(l, PixelOrder::BGR), classifier.classify(r, PixelOrder::BGR)};
  const std::vector<int> without_red = {1, 2, 3};
  EXPECT_FALSE(leavesDroppedBallInView(setup, labels, truth, without_red));
  EXPECT_TRUE(leavesDroppedBallInView(setup, labels, turned, without_red));
  EXPECT_FALSE(leavesDroppedBallInView(setup, labels, turned, {0, 1, 2, 3}));  // nothing dropped
  // A marker seen face on: the red ball dropped has no nearer ball beside it.
  Pose face_on;
  face_on.t = Eigen::Vector3d(0.0, 0.0, 0.7);
  renderer.render(face_on, SceneExtras(), 42, &l, &r);
  const LabelImage face[2] = {classifier.classify(l, PixelOrder::BGR), classifier.classify(r, PixelOrder::BGR)};
  EXPECT_FALSE(leavesDroppedBallInView(setup, face, face_on, without_red));
  // The whole estimator on the first pair: right, or not valid.
  renderer.render(truth, SceneExtras(), 42, &l, &r);
  const auto est = makePoseEstimator(model, renderer.rig(), unbudgeted());
  const PoseEstimate e = est->estimate(l, r, PixelOrder::BGR);
  if (e.valid)
  {
    EXPECT_LT((e.pose.t - truth.t).norm(), 0.010);
    EXPECT_LT(degBetween(e.pose, truth), 5.0);
  }
}

// The fit drops the sphere whose absence leaves the others consistent, not the one that misses most with all of
// them: a centre pulled aside (a ball half hidden behind a nearer one, whose crescent's centre moves in both views)
// pulls the fit, and a right sphere can then miss more than it. Dropping the worst miss first lost 16 of these 192
// fits (two right spheres dropped) and kept the wrong sphere in 74 more.
TEST(Refinement, FitDropsTheSphereThatDisagrees)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  int cases = 0, dropped_bad = 0;
  for (const Pose& truth : {makePose(-0.07, 0.05, 0.7, 2, 1, 0, 26), makePose(0.04, -0.02, 0.9, 0, 1, 1, 40),
                            makePose(0.0, 0.0, 0.6, 1, 0, 0, 45)})
  {
    for (std::size_t bad = 0; bad < model.spheres.size(); ++bad)
    {
      for (int k = 0; k < 16; ++k)
      {
        std::vector<SphereMeasurement> m = exactMeasurements(model, setup, truth, Eigen::Vector2d(0.2, 0.2));
        const double a = M_PI * k / 8.0;
        for (Eigen::Vector2d& uv : m[bad].uv)
        {
          uv += 12.0 * Eigen::Vector2d(std::cos(a), std::sin(a));
        }
        Pose fit;
        double rms = 0.0;
        ++cases;
        ASSERT_TRUE(detail::fitConsistent(setup.rig, &m, truth, 0.002, &fit, &rms)) << bad << " " << k;
        ASSERT_GE(m.size(), 3u) << bad << " " << k;
        const bool bad_kept = std::any_of(
            m.begin(), m.end(), [&](const SphereMeasurement& x) { return x.sphere == static_cast<int>(bad); });
        if (!bad_kept)
        {
          ++dropped_bad;
          EXPECT_LT((fit.t - truth.t).norm(), 1e-4);
          EXPECT_LT(rms, 1e-5);
        }
      }
    }
  }
  EXPECT_EQ(cases, 192);
  EXPECT_GE(dropped_bad, 180) << "of " << cases;
}

// Cards of their own colour just behind three of the four balls: those balls' blobs merge with the cards, and the
// paper's fitness at the truth is under occlusion.min_fitness, because each of their rings reads its own colour.
// Found by the outline search and judged by the fitness without those rings, the pose is valid. That evidence is
// weaker than the rings', so where the frame's budget cut the search short (the clock below spends it before the
// outline search is done) no rival the whole search would have found can be ruled out, and the frame is refused:
// in the photo_same_hue row, such a cut search once accepted a pose 13 mm and 12 degrees off.
TEST(PoseEstimator, OutlineEvidenceAloneNeedsAWholeSearch)
{
  const ObjectModel model = defaultModel();
  for (const double tilt : {0.0, 15.0})
  {
    const Pose truth = makePose(0.02, -0.01, 0.7, 1, 1, 0, tilt);
    RenderOptions ro;
    ro.background_depth_m = truth.t.z() + 0.03;
    StereoRenderer renderer(model, ro);
    cv::Mat l, r;
    renderer.render(truth, cardsBehind(model, truth, ro, {0, 1, 2}), 3, &l, &r);
    const auto whole = makePoseEstimator(model, renderer.rig(), unbudgeted());
    const PoseEstimate e = whole->estimate(l, r, PixelOrder::BGR);
    ASSERT_TRUE(e.valid) << "tilt " << tilt << ": fitness " << e.fitness << ", stop " << stopReasonName(e.stop);
    EXPECT_LT(e.fitness, whole->params().occlusion.min_fitness) << "the rings of the merged balls cost it";
    EXPECT_LT((e.pose.t - truth.t).norm(), 0.002);
    EXPECT_LT(degBetween(e.pose, truth), 1.0);

    const PoseEstimate c = estimateOnSteppingClock(model, renderer.rig(), unbudgeted(), 15.0, 2.0, l, r);
    EXPECT_FALSE(c.valid) << "tilt " << tilt << ": fitness " << c.fitness;
    EXPECT_EQ(c.stop, StopReason::Budget) << stopReasonName(c.stop);
    EXPECT_TRUE(c.pose.t.allFinite());
    // The blob stage spent the budget: no label pyramid, no GA attempt; the frame ends at its best blob pose.
    EXPECT_EQ(c.attempts, 0);
    EXPECT_EQ(c.generations, 0);
    EXPECT_TRUE(c.from_blobs);
  }
}

// An attempt the budget cuts is a search half done: its best so far below min_fitness displaces no pose the search
// holds, and is not valid by its fitted spheres (the occlusion rule). Hidden-ball frames, valid below min_fitness
// unbudgeted, on a clock that advances per reading, at every budget from one that leaves no GA to one that leaves
// a whole attempt.
TEST(PoseEstimator, ACutAttemptDisplacesNoPoseBelowMinFitness)
{
  const ObjectModel model = defaultModel();
  const EstimatorParams whole = unbudgeted();
  AccuracyOptions o;
  o.pairs = 8;  // the eighth of the row's pairs needs the rule
  o.render.hidden_balls = 1;
  CapturedPairs frames;
  std::vector<std::size_t> below;  // the pairs valid below min_fitness
  o.on_pair = [&](const AccuracyPair& p)
  {
    if (p.estimate->valid && p.estimate->fitness < whole.min_fitness)
    {
      below.push_back(frames.pairs.size());
    }
    frames(p);
  };
  measureAccuracy(model, whole, o);
  ASSERT_FALSE(below.empty()) << "no hidden-ball pair needed the occlusion rule";
  int cut_attempts = 0, valid_whole = 0;
  for (const std::size_t i : below)
  {
    for (double budget = 1.0; budget <= 60.0; budget += testShort() ? 3.0 : 1.0)
    {
      const PoseEstimate e = estimateOnSteppingClock(model, *frames.rig, whole, budget, 0.25, frames.pairs[i].first,
                                                     frames.pairs[i].second);
      const bool attempt_done = e.generations >= whole.ga.generations;
      if (e.attempts == 1 && !attempt_done && e.fitness < whole.min_fitness)
      {
        ++cut_attempts;
        EXPECT_TRUE(e.from_blobs || !e.valid) << "pair " << i << ", " << budget << " ms: fitness " << e.fitness;
        EXPECT_EQ(e.from_blobs, e.seeds > 0) << "pair " << i << ", " << budget << " ms";
      }
      valid_whole += e.valid && attempt_done && e.fitness < whole.min_fitness;
    }
  }
  EXPECT_GT(cut_attempts, 0) << "no budget cut the first attempt";
  EXPECT_GT(valid_whole, 0) << "no budget left a whole attempt";
}

// Where two balls still form blobs and the others merged with cards of their colour, the sweep about the two
// settles the pose by the others' outlines before any piece is searched; where only one forms a blob, the pieces
// are searched (the budget's clock is read before each), and their circles complete it.
TEST(BlobSeeds, TwoBlobsAndClearOutlinesNeedNoPieceSearch)
{
  const ObjectModel model = defaultModel();
  const Pose truth = makePose(0.02, -0.01, 0.7, 1, 1, 0, 15);
  RenderOptions ro;
  ro.background_depth_m = truth.t.z() + 0.03;
  StereoRenderer renderer(model, ro);
  const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  const LabelClassifier classifier(model.colors);
  for (const std::vector<std::size_t>& merged : {std::vector<std::size_t>{0, 1}, std::vector<std::size_t>{0, 1, 2}})
  {
    cv::Mat l, r;
    renderer.render(truth, cardsBehind(model, truth, ro, merged), 3, &l, &r);
    const LabelImage labels[2] = {classifier.classify(l, PixelOrder::BGR), classifier.classify(r, PixelOrder::BGR)};
    BlobSeedOptions o;
    o.images[0] = l;
    o.images[1] = r;
    int clock_reads = 0;
    o.out_of_time = [&clock_reads]
    {
      ++clock_reads;
      return false;
    };
    BlobSeeder seeder(setup, labels, o);
    ASSERT_TRUE(seeder.canSearchOutlines()) << merged.size() << " merged";
    EXPECT_TRUE(seeder.blobPoses().empty()) << "fewer than three balls form blobs";
    const std::vector<Pose> seeds = seeder.withOutlines();
    ASSERT_FALSE(seeds.empty());
    double best_mm = 1e9, best_deg = 1e9;
    for (const Pose& s : seeds)
    {
      if ((s.t - truth.t).norm() * 1e3 < best_mm)
      {
        best_mm = (s.t - truth.t).norm() * 1e3;
        best_deg = degBetween(s, truth);
      }
    }
    EXPECT_LT(best_mm, 10.0) << merged.size() << " merged";  // a seed, refined later
    EXPECT_LT(best_deg, 10.0) << merged.size() << " merged";
    if (merged.size() == 2)
    {
      EXPECT_EQ(clock_reads, 0) << "the sweep about the two blobs settled it";
    }
    else
    {
      EXPECT_GT(clock_reads, 0) << "one blob: the pieces were searched";
    }
    EXPECT_FALSE(seeder.cut());
  }
}
