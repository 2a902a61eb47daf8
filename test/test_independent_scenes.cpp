// Images this package did not render: POV-Ray scenes (scripts/povray_scenes.py: Phong-shaded balls with
// highlights in a textured room), with fresh pixel noise and JPEG on every frame. Tracking a static marker must
// stay valid on every frame without a cold search after the first, and steady; a slow drift too; cold frames of
// random poses are found. Real photographs behind the marker (plasma-workspace-wallpapers): never a wrong pose,
// and a scene without the marker is refused.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/pose_estimator.h"
#include "stereo_ga_pose/render/accuracy.h"
#include "stereo_ga_pose/render/independent_scenes.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
using Scenes = SceneSet;

/// Where the POV-Ray scenes are rendered once: $SGP_POVRAY_CACHE (test.sh shares one between its builds), else
/// the build tree's.
std::string sceneCache()
{
  const char* cache = std::getenv("SGP_POVRAY_CACHE");
  return cache ? cache : SGP_POVRAY_CACHE;
}

/// The photo rows' options for held-out frames: 12 pairs, seed 3 (docs/accuracy.md's figures are seed 7).
AccuracyOptions heldOutPhotos()
{
  AccuracyOptions base;
  base.pairs = 12;
  base.seed = 3;
  base.povray_script = sourcePath("scripts/povray_scenes.py");
  base.povray_cache = sceneCache();
  return base;
}

/// The scenes of `scripts/povray_scenes.py --poses kind --count n`, from sceneCache().
Scenes povrayScenes(const std::string& kind, int count, int seed = 1)
{
  try
  {
    return povraySceneSet(sourcePath("scripts/povray_scenes.py"), sceneCache(), kind, count, seed);
  }
  catch (const std::exception& e)
  {
    ADD_FAILURE() << e.what();
    return {};
  }
}

/// A camera's frame: the clean render with Gaussian noise (sigma 2) and, with `jpeg`, a JPEG round trip
/// (quality 90, 4:2:0 chroma).
cv::Mat noisy(const cv::Mat& clean, std::mt19937_64& rng, bool jpeg)
{
  return degradeFrame(clean, rng, 2.0, jpeg ? 90 : 0);
}

struct TrackStats
{
  int frames = 0, invalid = 0, cold_after_first = 0;
  Eigen::Vector3d t_std = Eigen::Vector3d::Zero();
  double r_std_deg = 0.0, max_err_mm = 0.0, max_err_deg = 0.0;
};

/// Tracks `frames` frames; frame i shows scene i / repeat with its own noise.
TrackStats track(const Scenes& s, int frames, int repeat, bool jpeg)
{
  EstimatorParams p = unbudgeted();
  p.tracking.enabled = true;
  const auto est = makePoseEstimator(defaultModel(), s.rig, p);
  std::mt19937_64 rng(11);
  TrackStats st;
  std::vector<Eigen::Vector3d> dt;
  std::vector<Eigen::Vector3d> dr;
  for (int i = 0; i < frames; ++i)
  {
    const int k = std::min(static_cast<int>(s.left.size()) - 1, i / repeat);
    const PoseEstimate e = est->estimate(noisy(s.left[k], rng, jpeg), noisy(s.right[k], rng, jpeg), PixelOrder::BGR);
    ++st.frames;
    st.invalid += !e.valid;
    st.cold_after_first += i > 0 && !e.tracked;
    if (e.valid)
    {
      dt.push_back(e.pose.t - s.truth[k].t);
      const Eigen::AngleAxisd aa(e.pose.q * s.truth[k].q.conjugate());
      dr.push_back(aa.axis() * aa.angle());
      st.max_err_mm = std::max(st.max_err_mm, 1000 * dt.back().norm());
      st.max_err_deg = std::max(st.max_err_deg, aa.angle() * 180 / M_PI);
    }
  }
  if (dt.size() > 1)
  {
    Eigen::Vector3d mt = Eigen::Vector3d::Zero(), mr = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < dt.size(); ++i)
    {
      mt += dt[i];
      mr += dr[i];
    }
    mt /= dt.size();
    mr /= dr.size();
    double r2 = 0.0;
    for (std::size_t i = 0; i < dt.size(); ++i)
    {
      st.t_std += (dt[i] - mt).cwiseAbs2();
      r2 += (dr[i] - mr).squaredNorm();
    }
    st.t_std = (st.t_std / (dt.size() - 1)).cwiseSqrt();
    st.r_std_deg = std::sqrt(r2 / (dr.size() - 1)) * 180 / M_PI;
  }
  std::cout << (jpeg ? "JPEG: " : "raw: ") << "tracked " << st.frames << " frames: " << st.invalid << " invalid, "
            << st.cold_after_first << " cold after the first; std " << 1000 * st.t_std.transpose() << " mm, "
            << st.r_std_deg << " deg; max error " << st.max_err_mm << " mm, " << st.max_err_deg << " deg\n";
  return st;
}
}  // namespace

TEST(IndependentScenes, UnfinishedRendersOfEndedProcessesAreRemoved)
{
  namespace fs = std::filesystem;
  const fs::path cache = fs::temp_directory_path() / ("sgp_stale_parts_" + std::to_string(::getpid()));
  fs::remove_all(cache);
  fs::create_directories(cache);
  const pid_t child = ::fork();  // a process that has ended: its pid is free
  ASSERT_GE(child, 0);
  if (child == 0)
  {
    ::_exit(0);
  }
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);
  const std::string dead = "random_8.part" + std::to_string(child), live = "random_8.part" + std::to_string(::getpid());
  for (const std::string& d :
       {dead, live, std::string("random_8"), std::string("random_8.partial"), std::string("random_8.part")})
  {
    fs::create_directories(cache / d);
    std::ofstream(cache / d / "left_0000.png") << "x";
  }
  EXPECT_EQ(removeStaleSceneParts(cache.string()), 1);
  EXPECT_FALSE(fs::exists(cache / dead));
  for (const char* kept : {"random_8", "random_8.partial", "random_8.part"})
  {
    EXPECT_TRUE(fs::exists(cache / kept)) << kept;
  }
  EXPECT_TRUE(fs::exists(cache / live)) << "a running process's render";
  EXPECT_EQ(removeStaleSceneParts((cache / "missing").string()), 0);
  fs::remove_all(cache);
}

TEST(IndependentScenes, TrackingAStaticMarkerStaysValidAndSteady)
{
  const Scenes s = povrayScenes("static", 1);
  ASSERT_EQ(s.left.size(), 1u);
  const int frames = testShort() ? 100 : 300;
  // Pixel noise only: the steady state a servo rests on (measured 0.041 mm in z, 0.011 deg).
  const TrackStats raw = track(s, frames, frames, false);
  EXPECT_EQ(raw.invalid, 0);
  EXPECT_EQ(raw.cold_after_first, 0);
  EXPECT_LT(raw.max_err_mm, 1.5);
  EXPECT_LT(raw.max_err_deg, 0.4);
  EXPECT_LE(raw.t_std.maxCoeff(), 0.05e-3);
  EXPECT_LE(raw.r_std_deg, 0.02);
  // Through JPEG the chroma is subsampled and blocky: still valid on every frame, with more scatter (measured
  // 0.155 mm in z, 0.066 deg; bounds with room for the noise of 300 frames).
  const TrackStats jpeg = track(s, frames, frames, true);
  EXPECT_EQ(jpeg.invalid, 0);
  EXPECT_EQ(jpeg.cold_after_first, 0);
  EXPECT_LT(jpeg.max_err_mm, 2.0);
  EXPECT_LT(jpeg.max_err_deg, 0.5);
  EXPECT_LE(jpeg.t_std.maxCoeff(), 0.25e-3);
  EXPECT_LE(jpeg.r_std_deg, 0.12);
}

TEST(IndependentScenes, TrackingASlowDriftStaysValid)
{
  const Scenes s = povrayScenes("drift", 20);
  ASSERT_EQ(s.left.size(), 20u);
  const TrackStats st = track(s, testShort() ? 60 : 100, 5, true);
  EXPECT_EQ(st.invalid, 0);
  EXPECT_EQ(st.cold_after_first, 0);
  EXPECT_LT(st.max_err_mm, 2.0);
  EXPECT_LT(st.max_err_deg, 0.5);
}

// Cold frames of random poses (0.55-1.0 m, tilted up to 40 degrees), a held-out set (seed 2; the bench's is seed 1),
// through noise and JPEG: found, accurate, and mostly by the blob pose alone (search.seed_stop), which then reports
// what the GA would (measured: 20/20, median 0.32 mm, 20 of 20 without the GA). A seed below ga.stop_fitness
// ends the search from search.seed_stop_fitness on; with that bound at the stop fitness the GA confirms it.
TEST(IndependentScenes, ColdFramesAreFoundMostlyWithoutTheGa)
{
  const Scenes s = povrayScenes("random", 20, 2);
  ASSERT_EQ(s.left.size(), 20u);
  const auto est = makePoseEstimator(defaultModel(), s.rig, unbudgeted());
  EstimatorParams off = unbudgeted();
  off.seed_stop = false;
  const auto ga = makePoseEstimator(defaultModel(), s.rig, off);
  EstimatorParams confirm = unbudgeted();
  confirm.seed_stop_fitness = confirm.ga.stop_fitness;
  const auto confirming = makePoseEstimator(defaultModel(), s.rig, confirm);
  int below_stop = 0;
  std::mt19937_64 rng(3);
  const std::size_t n = testShort() ? 8 : s.left.size();
  int found = 0, wrong = 0, seeded = 0;
  std::vector<double> err_mm;
  for (std::size_t i = 0; i < n; ++i)
  {
    const cv::Mat l = noisy(s.left[i], rng, true), r = noisy(s.right[i], rng, true);
    const PoseEstimate e = est->estimate(l, r, PixelOrder::BGR);
    const FrameError f = compareToTruth(e, s.truth[i], AccuracyOptions());  // within 10 mm and 5 degrees
    found += f.success;
    wrong += f.valid && !f.success;
    if (f.success)
    {
      err_mm.push_back(1000.0 * f.translation_m);
    }
    if (e.stop == StopReason::Seed)
    {
      ++seeded;
      EXPECT_EQ(e.attempts, 0);
      const PoseEstimate g = ga->estimate(l, r, PixelOrder::BGR);
      EXPECT_TRUE(g.valid) << "pair " << i;
      EXPECT_LT((g.pose.t - e.pose.t).norm(), 0.002) << "pair " << i << ": the GA would report another pose";
      if (e.fitness < confirm.ga.stop_fitness)
      {
        ++below_stop;
        const PoseEstimate c = confirming->estimate(l, r, PixelOrder::BGR);
        EXPECT_NE(c.stop, StopReason::Seed) << "pair " << i << ": below the stop fitness, the GA confirms";
        EXPECT_GE(c.attempts, 1) << "pair " << i;
        EXPECT_LT((c.pose.t - e.pose.t).norm(), 0.002) << "pair " << i;
      }
    }
  }
  EXPECT_GE(below_stop, 1) << "JPEG and noise keep some seeds below the stop fitness";
  std::sort(err_mm.begin(), err_mm.end());
  const double med = err_mm.empty() ? 1e9 : err_mm[err_mm.size() / 2];
  std::cout << "cold: " << found << "/" << n << " found, " << wrong << " valid but wrong, median " << med << " mm, "
            << seeded << " without the GA\n";
  EXPECT_EQ(wrong, 0);
  EXPECT_GE(found, static_cast<int>(n) - 1);
  EXPECT_LE(med, 0.5);
  EXPECT_GE(seeded, static_cast<int>(n) / 2);
}

// The photo conditions of `accuracy --conditions` on held-out poses and photos (seed 3; the figures in
// docs/accuracy.md are seed 7): a wrong pose is worse than a refusal, so none may be valid but wrong, and without
// the marker every frame is refused. Where a ball sits against a background of its own hue its blob merges with
// it and only its outline finds it (circles of high outline support, poses swept about two balls that do form
// blobs); the bounds below are today's less one frame (another CPU's arithmetic may turn
// one), to catch a regression, not the goal.
TEST(PhotoScenes, RealPhotographsBehindTheMarkerGiveNoWrongPose)
{
  const AccuracyOptions base = heldOutPhotos();
  const std::map<std::string, int> at_least = {
      {"photo_wall", 11}, {"photo_card", 11}, {"photo_same_hue", 11}, {"photo_dim", 11}, {"photo_no_marker", 12}};
  for (const auto& [name, o] : photoConditions(base))
  {
    if (testShort() && name != "photo_card" && name != "photo_no_marker")
    {
      continue;  // the sanitizer and emulated jobs: the card (every ring on a photo) and the refusals
    }
    AccuracyReport r;
    try
    {
      r = measureAccuracy(defaultModel(), unbudgeted(), o);
    }
    catch (const std::exception& e)
    {
      ADD_FAILURE() << name << ": " << e.what();
      continue;
    }
    const int ok = static_cast<int>(std::lround(r.success_rate * o.pairs));
    std::printf("%s: %d/%d, %d valid but wrong, median %.2f mm, %.1f ms\n", name.c_str(), ok, o.pairs,
                r.valid_but_wrong, 1000 * r.median_translation_m, r.median_ms);
    EXPECT_EQ(r.valid_but_wrong, 0) << name;
    EXPECT_GE(ok, at_least.at(name)) << name;
  }
}

// A frame cut short by the budget is valid below min_fitness by its fitted spheres (the occlusion rule) only where
// a search step ran to its end (SearchResult::settled): replayed at tight budgets on a clock that advances per
// reading, photo_same_hue frames had given a cut attempt's best so far (18 mm, 31 degrees off) and a cut blob
// stage's three-ball pose (7.6 degrees off) as valid. Every frame of the row at every budget from one that
// leaves no GA to one that leaves whole attempts: none valid but wrong (on these held-out frames none was before
// either; the same replay of docs/accuracy.md's row found both).
TEST(PhotoScenes, NoBudgetCutsAPhotoFrameToAWrongPose)
{
  const AccuracyOptions base = heldOutPhotos();
  const ObjectModel model = defaultModel();
  for (const auto& [name, o_row] : photoConditions(base))
  {
    if (name != "photo_same_hue")
    {
      continue;
    }
    AccuracyOptions o = o_row;
    CapturedPairs frames;
    std::vector<Pose> truths;
    o.on_pair = [&](const AccuracyPair& p)
    {
      frames(p);
      truths.push_back(p.truth);
    };
    try
    {
      measureAccuracy(model, unbudgeted(), o);
    }
    catch (const std::exception& e)
    {
      ADD_FAILURE() << name << ": " << e.what();
      continue;
    }
    ASSERT_EQ(frames.pairs.size(), truths.size());
    int valid = 0, refused = 0;
    for (std::size_t i = 0; i < frames.pairs.size(); ++i)
    {
      for (double budget = 1.0; budget <= 40.0; budget += testShort() ? 3.0 : 1.0)
      {
        const PoseEstimate e = estimateOnSteppingClock(model, *frames.rig, unbudgeted(), budget, 0.2,
                                                       frames.pairs[i].first, frames.pairs[i].second);
        const double mm = 1000.0 * (e.pose.t - truths[i].t).norm(), deg = degBetween(e.pose, truths[i]);
        EXPECT_TRUE(!e.valid || (mm <= 10.0 && deg <= 5.0))
            << name << " pair " << i << ", " << budget << " ms: " << mm << " mm, " << deg << " deg, fitness "
            << e.fitness << ", stop " << stopReasonName(e.stop) << ", " << e.generations << " generations";
        valid += e.valid;
        refused += !e.valid;
      }
    }
    std::printf("%s: %d valid, %d refused\n", name.c_str(), valid, refused);
    EXPECT_GT(valid, refused) << name;
  }
}
