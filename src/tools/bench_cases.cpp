#include "bench_cases.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/imgproc.hpp>

#include "common.h"
#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/data_paths.h"
#include "stereo_ga_pose/core/multi_pose_estimator.h"
#include "stereo_ga_pose/core/refinement.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/accuracy.h"
#include "stereo_ga_pose/render/independent_scenes.h"
#include "stereo_ga_pose/render/stereo_renderer.h"
#ifdef SGP_HAVE_VISP
#include "stereo_ga_pose/control/pbvs_controller.h"
#endif

namespace stereo_ga_pose
{
namespace bench
{
// n poses around `truth`: a quarter near the optimum, as late generations are, the rest further out.
std::vector<Pose> populationAround(const Pose& truth, int n, std::mt19937_64& rng)
{
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<Pose> pop;
  for (int i = 0; i < n; ++i)
  {
    Pose p = truth;
    const double s = (i % 4 == 0) ? 0.003 : 0.05;
    p.t += s * Eigen::Vector3d(N(rng), N(rng), N(rng));
    p.q = (Eigen::Quaterniond(Eigen::AngleAxisd(10 * s * N(rng), Eigen::Vector3d::UnitX())) * p.q).normalized();
    pop.push_back(p);
  }
  return pop;
}

namespace
{
struct Scene
{
  ObjectModel model;
  std::unique_ptr<StereoRenderer> renderer;
  Pose truth;
  cv::Mat left, right;
  LabelImage labels[2];
  StereoFrame frame;             // the same labels with their images, as the estimator gives them to the refinement
  std::vector<Pose> population;  // a paper-sized population around and away from the truth
  // The same truth seen by the verged, distorted rig's raw cameras (input raw).
  std::unique_ptr<StereoRenderer> verged;
  LabelImage raw_labels[2];

  Scene()
  {
    model = tools::loadModelOrDefault("");
    renderer = std::make_unique<StereoRenderer>(model, RenderOptions());
    std::mt19937_64 rng(11);
    truth = renderer->randomPose(rng, 0.5, 1.0, 45.0);
    renderer->render(truth, SceneExtras(), 5, &left, &right);
    labels[0] = classify(left, PixelOrder::BGR, model.colors);
    labels[1] = classify(right, PixelOrder::BGR, model.colors);
    frame.images[0] = left;
    frame.images[1] = right;
    frame.labels = StereoLabels(labels[0], labels[1]);
    population = randomPopulation(40, rng);
    verged = std::make_unique<StereoRenderer>(model, RenderOptions::verged());
    cv::Mat rl, rr;
    verged->render(truth, SceneExtras(), 5, &rl, &rr);
    raw_labels[0] = classify(rl, PixelOrder::BGR, model.colors);
    raw_labels[1] = classify(rr, PixelOrder::BGR, model.colors);
  }

  std::vector<Pose> randomPopulation(int n, std::mt19937_64& rng) const { return populationAround(truth, n, rng); }
};

Scene& scene()
{
  static Scene s;
  return s;
}

StereoRig rig() { return scene().renderer->rig(); }

void BM_Classify(benchmark::State& st, SimdLevel level)
{
  Scene& s = scene();
  const LabelClassifier classifier(s.model.colors, level);
  for (auto _ : st)
  {
    benchmark::DoNotOptimize(classifier.classify(s.left, PixelOrder::BGR));
  }
  st.counters["pixels_per_s"] = benchmark::Counter(640.0 * 480.0, benchmark::Counter::kIsIterationInvariantRate);
}

// The default marker's and the tool marker's colours together (8 classes, one gate): the shared classification of
// a node with both models.
void BM_ClassifyTwoModels(benchmark::State& st)
{
  Scene& s = scene();
  const ObjectModel tool = ObjectModel::loadFile(packageDataFile("config/model_tool.yaml"));
  const std::vector<ColorClass> colors = sharedColorClasses({&s.model, &tool});
  const LabelClassifier classifier(colors);
  for (auto _ : st)
  {
    benchmark::DoNotOptimize(classifier.classify(s.left, PixelOrder::BGR));
  }
  st.counters["pixels_per_s"] = benchmark::Counter(640.0 * 480.0, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ClassifyReference(benchmark::State& st)
{
  Scene& s = scene();
  for (auto _ : st)
  {
    benchmark::DoNotOptimize(classify(s.left, PixelOrder::BGR, s.model.colors));
  }
}

void BM_Dilate(benchmark::State& st, int radius)
{
  Scene& s = scene();
  for (auto _ : st)
  {
    benchmark::DoNotOptimize(dilateLabels(s.labels[0], radius, static_cast<int>(s.model.colors.size())));
  }
}

// One generation's scoring: `make` gives the backend, `points` the evaluation points per area.
void fitnessGeneration(benchmark::State& st, std::unique_ptr<FitnessBackend> backend, int population, int points,
                       bool raw = false)
{
  Scene& s = scene();
  ObjectModel model = s.model;
  model.sampling.inner_points = model.sampling.outer_points = points;
  const EvaluationSetup setup =
      EvaluationSetup::build(model, raw ? StereoRig::raw(s.verged->left(), s.verged->right()) : rig());
  backend->configure(setup);
  if (raw)
  {
    backend->upload(s.raw_labels[0], s.raw_labels[1]);
  }
  else
  {
    backend->upload(s.labels[0], s.labels[1]);
  }
  std::mt19937_64 rng(3);
  const std::vector<Pose> pop = population == 40 ? s.population : s.randomPopulation(population, rng);
  std::vector<StereoCounts> counts;
  for (auto _ : st)
  {
    backend->evaluate(pop, counts);
    benchmark::DoNotOptimize(counts.data());
  }
  st.counters["points_per_s"] = benchmark::Counter(static_cast<double>(pop.size()) * 2 * setup.pointsPerCamera(),
                                                   benchmark::Counter::kIsIterationInvariantRate);
  DeviceTiming t;
  if (backend->deviceTiming(&t))
  {
    st.counters["transfer_us"] = 1000.0 * t.transfer_ms;
    st.counters["compute_us"] = 1000.0 * t.compute_ms;
  }
}

void BM_FitnessGeneration(benchmark::State& st, const std::string& name, int population)
{
  std::unique_ptr<FitnessBackend> backend;
  try
  {
    backend = makeBackend(namedBackend(name));
  }
  catch (const std::exception& e)
  {
    st.SkipWithError(e.what());
    for (auto _ : st)
    {
    }
    return;
  }
  fitnessGeneration(st, std::move(backend), population, 24);
}

// Raw input: the paper workload through the verged rig's K and D (per-sphere lens quadratics; cpu backend).
void BM_FitnessRaw(benchmark::State& st, SimdLevel level)
{
  fitnessGeneration(st, std::make_unique<CpuFastBackend>(0, level), 40, 24, true);
}

// The paper workload (40 individuals, 24 points per area, one level) as a whole search of 50 generations that
// never stops early, on the device GA `name` or the host GA (cpu): the time per generation, transfers included.
void BM_GaGeneration(benchmark::State& st, const std::string& name)
{
  Scene& s = scene();
  std::unique_ptr<FitnessBackend> backend;
  try
  {
    BackendOptions o = namedBackend(name);
    const char* type = std::getenv("SGP_TEST_OPENCL_DEVICE_TYPE");  // scripts/gpu_check.sh: the GPU
    o.opencl.device_type = type ? type : "any";
    backend = makeBackend(o);
  }
  catch (const std::exception& e)
  {
    st.SkipWithError(e.what());
    for (auto _ : st)
    {
    }
    return;
  }
  const EvaluationSetup setup = EvaluationSetup::build(s.model, rig());
  backend->configure(setup);
  GeneticSearch ga(GaParams::paperPreset(), *backend);
  LabelIds ids;
  const StereoLabels labels(s.labels[0], s.labels[1], ids.next());
  LabelledScorer scorer(*backend);
  constexpr int kGenerations = 50;
  const auto request = [&](int generations)
  {
    GaRequest req;
    req.gu = &ga.packedIntegers();
    req.gd = &ga.packedReals();
    GaLevelRequest l;
    l.left = &labels.left;
    l.right = &labels.right;
    l.labels_id = labels.id;
    l.space = packSpace(coldSearchSpace(EstimatorParams(), rig()));
    l.generations = generations;
    l.run = ga.reserveRuns(1);
    req.levels.push_back(l);
    return req;
  };
  bool warm = false;
  double wall_us = 0.0;
  long runs = 0;
  for (auto _ : st)
  {
    if (!warm)
    {
      // The first launch compiles the kernel for its work-group size (PoCL): not part of a generation.
      st.PauseTiming();
      GaOutcome o;
      backend->runGeneticSearch(request(1), &o);
      warm = true;
      st.ResumeTiming();
    }
    const auto t0 = std::chrono::steady_clock::now();
    const GaRequest req = request(kGenerations);
    GaOutcome out;
    if (!backend->runGeneticSearch(req, &out))
    {
      out = ga.runOnHost(req, [&](const GaLevelRequest& lv) { scorer.use(*lv.left, *lv.right, lv.labels_id); });
    }
    benchmark::DoNotOptimize(out.fitness.data());
    wall_us += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    ++runs;
  }
  // Wall time (a device works while the host thread waits), per generation.
  st.counters["us_per_generation"] = wall_us / static_cast<double>(std::max(1L, runs) * kGenerations);
}

// Refinement after the GA on the bench scene: blob centroids with the conic correction, then the weighted
// reprojection fit in both images.
// BM_Refine/centroids: refine.edges off with three passes of the blobs' centroids, for what the sub-pixel edges
// cost.
#ifdef SGP_HAVE_VISP
// One servo update: a pose near the goal (as while converging) in, the saturated twist out.
void BM_ServoUpdate(benchmark::State& st)
{
  PbvsController servo{ServoParams()};
  servo.setEnabled(true, 0.0);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 0.01);
  std::vector<Pose> poses(256);
  for (Pose& p : poses)
  {
    p.t = ServoParams().desired.t + Eigen::Vector3d(n(rng), n(rng), n(rng));
    p.q = Eigen::Quaterniond(Eigen::AngleAxisd(10 * n(rng), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()));
  }
  std::size_t i = 0;
  double t = 0.0;
  for (auto _ : st)
  {
    const ServoOutput out = servo.update(poses[i++ % poses.size()], t, t);
    benchmark::DoNotOptimize(out.twist.data());
    t += 1.0 / 30.0;
  }
}
#endif

void BM_Refine(benchmark::State& st, bool edges)
{
  Scene& s = scene();
  const EvaluationSetup setup = EvaluationSetup::build(s.model, rig());
  Pose start = s.truth;
  start.t += Eigen::Vector3d(0.001, -0.001, 0.002);  // where a converged GA leaves it
  RefineParams params;
  params.edges = edges;
  params.iterations = edges ? params.iterations : 3;
  for (auto _ : st)
  {
    benchmark::DoNotOptimize(refinePose(setup, s.frame, start, params));
  }
}

void BM_FitnessKernel(benchmark::State& st, SimdLevel level, int threads, int population, int points)
{
  fitnessGeneration(st, std::make_unique<CpuFastBackend>(threads, level), population, points);
}

// A frame's estimator on the backend `params.backend`; a device that cannot start skips the case (its
// summary keys print nan) rather than measuring the CPU fallback under the device's name.
std::unique_ptr<PoseEstimator> frameEstimator(benchmark::State& st, const EstimatorParams& params)
{
  Scene& s = scene();
  EstimatorParams p = params;
  if (const char* type = std::getenv("SGP_TEST_OPENCL_DEVICE_TYPE"))  // scripts/gpu_check.sh: the GPU
  {
    p.opencl.device_type = type;
  }
  auto est = makePoseEstimator(s.model, rig(), p);
  if (est->backend().name() != params.backend)
  {
    st.SkipWithError(("backend " + params.backend + " not usable: " + est->backendReason()).c_str());
    return nullptr;
  }
  // Warm up: PoCL compiles a kernel for its work-group size at the first launch (seconds), a GPU driver
  // likewise; a robot pays that once at start-up, not per frame.
  est->estimate(s.left, s.right, PixelOrder::BGR);
  est->reset();
  return est;
}

void BM_Frame(benchmark::State& st, EstimatorParams params, const std::string& backend)
{
  Scene& s = scene();
  params.backend = backend;
  const auto est = frameEstimator(st, params);
  if (!est)
  {
    for (auto _ : st)
    {
    }
    return;
  }
  const long before = est->backend().transfers();
  long frames = 0;
  for (auto _ : st)
  {
    est->reset();
    benchmark::DoNotOptimize(est->estimate(s.left, s.right, PixelOrder::BGR));
    ++frames;
  }
  // Host<->device transfers (buffer writes and reads) per frame, the first frame's configuration included.
  st.counters["transfers_per_frame"] =
      static_cast<double>(est->backend().transfers() - before) / static_cast<double>(std::max(1L, frames));
}

// Tracked frames: a moving sequence played forth and back (no jumps), the population carried over; the per-
// frame median and p99 and the valid share as counters.
void BM_FrameTracking(benchmark::State& st, const std::string& backend)
{
  Scene& s = scene();
  EstimatorParams p;
  p.tracking.enabled = true;
  p.backend = backend;
  const auto est = frameEstimator(st, p);
  if (!est)
  {
    for (auto _ : st)
    {
    }
    return;
  }
  // Rendered once for every backend's case.
  static const std::vector<Pose> seq = s.renderer->movingSequence(30, 30.0, 8);
  static std::vector<cv::Mat> ls, rs;
  for (std::size_t i = ls.size(); i < seq.size(); ++i)
  {
    cv::Mat l, r;
    s.renderer->render(seq[i], SceneExtras(), 1, &l, &r);
    ls.push_back(l);
    rs.push_back(r);
  }
  est->estimate(ls[0], rs[0], PixelOrder::BGR);  // the cold start
  std::vector<double> ms;
  int valid = 0, k = 1;
  const int n = static_cast<int>(seq.size()), period = 2 * n - 2;
  const long before = est->backend().transfers();
  for (auto _ : st)
  {
    const int i = k % period < n ? k % period : period - k % period;
    const PoseEstimate e = est->estimate(ls[i], rs[i], PixelOrder::BGR);
    ms.push_back(e.timing.total_ms);
    valid += e.valid;
    ++k;
  }
  st.counters["transfers_per_frame"] = static_cast<double>(est->backend().transfers() - before) /
                                       static_cast<double>(std::max<std::size_t>(1, ms.size()));
  st.counters["median_ms"] = median(ms);
  st.counters["p99_ms"] = percentile(ms, 0.99);
  st.counters["valid_fraction"] = static_cast<double>(valid) / static_cast<double>(std::max<std::size_t>(1, ms.size()));
}

// Cold starts at the defaults on random pairs (the accuracy tool's scenes, seed 7), three rounds: the median
// the speed target is about (one bench scene can be easy or hard), where the time goes and how many succeed.
void BM_FrameColdRandom(benchmark::State& st)
{
  Scene& s = scene();
  constexpr int kPairs = 24;
  std::mt19937_64 rng(7);
  std::vector<cv::Mat> ls, rs;
  std::vector<Pose> truths;
  for (int i = 0; i < kPairs; ++i)
  {
    truths.push_back(s.renderer->randomPose(rng, 0.5, 1.0, 45.0));
    cv::Mat l, r;
    s.renderer->render(truths.back(), s.renderer->randomExtras(truths.back(), rng), 7000 + i, &l, &r);
    ls.push_back(l);
    rs.push_back(r);
  }
  const auto est = makePoseEstimator(s.model, rig(), EstimatorParams());
  std::vector<double> total, cls, search;
  int ok = 0, first_round = 0;
  std::size_t i = 0;
  for (auto _ : st)
  {
    est->reset();
    const PoseEstimate e = est->estimate(ls[i], rs[i], PixelOrder::BGR);
    total.push_back(e.timing.total_ms);
    cls.push_back(e.timing.classify_ms);
    search.push_back(e.timing.search_ms);
    if (total.size() <= kPairs)
    {
      ++first_round;
      ok += compareToTruth(e, truths[i], AccuracyOptions()).success;
    }
    i = (i + 1) % kPairs;
  }
  st.counters["median_ms"] = median(total);
  st.counters["classify_median_ms"] = median(cls);
  st.counters["search_median_ms"] = median(search);
  st.counters["p90_ms"] = percentile(total, 0.9);
  st.counters["success_fraction"] = static_cast<double>(ok) / std::max(1, first_round);
}

// Cold starts at the defaults on images this package did not render: the 30 random pairs of
// scripts/povray_scenes.py (seed 1, rendered once into render/independent_scenes.h's cache), each with pixel noise
// (sigma 2) and JPEG (quality 90), two rounds. Skipped (summary keys nan) where POV-Ray is missing.
void BM_FrameColdIndependent(benchmark::State& st)
{
  static SceneSet set;
  static std::vector<cv::Mat> ls, rs;
  static std::string error;
  if (set.left.empty() && error.empty())
  {
    try
    {
      set = povraySceneSet(povrayScript(), defaultSceneCache(), "random", 30, 1,
                           packageDataFile("config/model_4ball.yaml"));
      std::mt19937_64 rng(5);
      for (std::size_t i = 0; i < set.left.size(); ++i)
      {
        ls.push_back(degradeFrame(set.left[i], rng, 2.0, 90));
        rs.push_back(degradeFrame(set.right[i], rng, 2.0, 90));
      }
    }
    catch (const std::exception& e)
    {
      error = e.what();
    }
  }
  if (!error.empty())
  {
    st.SkipWithError(("independent scenes unavailable: " + error).c_str());
    for (auto _ : st)
    {
    }
    return;
  }
  const ObjectModel& model = scene().model;
  const auto est = makePoseEstimator(model, set.rig, EstimatorParams());
  std::vector<double> total, err_mm;
  const std::size_t n = ls.size();
  int ok = 0, seed = 0, first_round = 0;
  double attempts = 0.0;
  std::size_t i = 0;
  for (auto _ : st)
  {
    est->reset();
    const PoseEstimate e = est->estimate(ls[i], rs[i], PixelOrder::BGR);
    total.push_back(e.timing.total_ms);
    if (total.size() <= n)
    {
      ++first_round;
      const FrameError f = compareToTruth(e, set.truth[i], AccuracyOptions());
      ok += f.success;
      seed += e.stop == StopReason::Seed;
      attempts += e.attempts;
      if (f.success)
      {
        err_mm.push_back(1000.0 * f.translation_m);
      }
    }
    i = (i + 1) % n;
  }
  st.counters["median_ms"] = median(total);
  st.counters["p90_ms"] = percentile(total, 0.9);
  st.counters["success_fraction"] = static_cast<double>(ok) / std::max(1, first_round);
  st.counters["seed_fraction"] = static_cast<double>(seed) / std::max(1, first_round);
  st.counters["attempts_mean"] = attempts / std::max(1, first_round);
  st.counters["median_error_mm"] = err_mm.empty() ? 0.0 : median(err_mm);
}

// A frame without the marker but with its four hues in view (same-hue discs on the background): the fitness
// bound allows restarts, so without ga.max_frame_ms every attempt runs. `budget_ms` < 0: the default budget.
void BM_FrameNoMarker(benchmark::State& st, double budget_ms)
{
  Scene& s = scene();
  Pose away;
  away.t = Eigen::Vector3d(0, 0, -1.0);
  SceneExtras extras;
  const double hues[] = {0.0, 120.0, 228.0, 55.0};
  for (int i = 0; i < 4; ++i)
  {
    extras.distractors.push_back({Eigen::Vector3d(-0.3 + 0.2 * i, 0.1 * (i % 2), 2.4), 0.03, hues[i]});
  }
  cv::Mat l, r;
  s.renderer->render(away, extras, 3, &l, &r);
  EstimatorParams p;
  if (budget_ms >= 0.0)
  {
    p.ga.max_frame_ms = budget_ms;
  }
  const auto est = makePoseEstimator(s.model, rig(), p);
  std::vector<double> ms;
  int valid = 0;
  for (auto _ : st)
  {
    est->reset();
    const PoseEstimate e = est->estimate(l, r, PixelOrder::BGR);
    ms.push_back(e.timing.total_ms);
    valid += e.valid;
  }
  st.counters["median_ms"] = median(ms);
  st.counters["max_ms"] = percentile(ms, 1.0);
  st.counters["valid_fraction"] = static_cast<double>(valid) / static_cast<double>(std::max<std::size_t>(1, ms.size()));
}

}  // namespace

std::vector<Case> registerCases()
{
  std::vector<Case> c;
  const auto add = [&](const std::string& name, auto&&... args)
  {
    benchmark::internal::Benchmark* b =
        benchmark::RegisterBenchmark(name.c_str(), std::forward<decltype(args)>(args)...);
    c.push_back({name, b});
    return b;
  };
  add("BM_Classify640x480", BM_Classify, SimdLevel::kBest)->Unit(benchmark::kMillisecond);
  add("BM_Classify640x480Reference", BM_ClassifyReference)->Unit(benchmark::kMillisecond);
  add("BM_Classify640x480/two_models", BM_ClassifyTwoModels)->Unit(benchmark::kMillisecond);
  for (SimdLevel level : {SimdLevel::kAvx2, SimdLevel::kNeon, SimdLevel::kScalar})
  {
    if (usableSimdLevel(level) == level && level != cpuSimdLevel())
    {
      const std::string n = simdLevelName(level);
      add("BM_Classify640x480/" + n, BM_Classify, level)->Unit(benchmark::kMillisecond);
      add("BM_FitnessKernel/" + n + "/40", BM_FitnessKernel, level, 1, 40, 24)->Unit(benchmark::kMicrosecond);
      add("BM_FitnessRaw/" + n + "/40", BM_FitnessRaw, level)->Unit(benchmark::kMicrosecond);
    }
  }
  for (int radius : {12, 4})
  {
    add("BM_Dilate640x480/" + std::to_string(radius), BM_Dilate, radius)->Unit(benchmark::kMillisecond);
  }
  std::vector<std::string> names = hostBackends();
  names.push_back("opencl");
  for (const std::string& name : names)
  {
    for (int pop : {40, 400, 4000})
    {
      add("BM_FitnessGeneration/" + name + "/" + std::to_string(pop), BM_FitnessGeneration, name, pop)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  add("BM_FitnessRaw/cpu/40", BM_FitnessRaw, SimdLevel::kBest)->Unit(benchmark::kMicrosecond);
  add("BM_FitnessKernel/one_thread/4000", BM_FitnessKernel, SimdLevel::kBest, 1, 4000, 24)
      ->Unit(benchmark::kMicrosecond);
  add("BM_FitnessKernel/96_points/40", BM_FitnessKernel, SimdLevel::kBest, 0, 40, 96)->Unit(benchmark::kMicrosecond);
  add("BM_Refine", BM_Refine, true)->Unit(benchmark::kMillisecond);
#ifdef SGP_HAVE_VISP
  add("BM_ServoUpdate", BM_ServoUpdate)->Unit(benchmark::kMicrosecond);
#endif
  add("BM_Refine/centroids", BM_Refine, false)->Unit(benchmark::kMillisecond);
  add("BM_FrameTracking", BM_FrameTracking, "cpu")->Iterations(300)->Unit(benchmark::kMillisecond);
  add("BM_Frame/paper_preset", BM_Frame, EstimatorParams::paperPreset(), "cpu")->Unit(benchmark::kMillisecond);
  add("BM_Frame/defaults", BM_Frame, EstimatorParams(), "cpu")->Unit(benchmark::kMillisecond);
  // The GA's cold frame (search.seed_stop off, so that the GA runs however plain the scene): what a backend
  // speeds up, on the CPU and on every other backend of this build.
  EstimatorParams gaFrame;
  gaFrame.seed_stop = false;
  add("BM_Frame/defaults_ga", BM_Frame, gaFrame, "cpu")->Unit(benchmark::kMillisecond);
  // The same frames on every other backend of this build (the devices: when they start here).
  for (const BackendInfo& b : listBackends())
  {
    if (!b.built || b.name == "cpu" || b.name == "xrt" || b.name == "xrt_ga")
    {
      continue;
    }
    add("BM_Frame/defaults_" + b.name, BM_Frame, gaFrame, b.name)->Unit(benchmark::kMillisecond);
    add("BM_FrameTracking/" + b.name, BM_FrameTracking, b.name)->Iterations(60)->Unit(benchmark::kMillisecond);
  }
  for (const char* name : {"cpu", "opencl_ga", "hls_ga_csim"})
  {
    add(std::string("BM_GaGeneration/") + name, BM_GaGeneration, std::string(name))->Unit(benchmark::kMillisecond);
  }
  add("BM_FrameColdRandom/defaults", BM_FrameColdRandom)->Iterations(72)->Unit(benchmark::kMillisecond);
  add("BM_FrameColdIndependent/defaults", BM_FrameColdIndependent)->Iterations(60)->Unit(benchmark::kMillisecond);
  add("BM_FrameNoMarker/default_budget", BM_FrameNoMarker, -1.0)->Iterations(20)->Unit(benchmark::kMillisecond);
  add("BM_FrameNoMarker/unbudgeted", BM_FrameNoMarker, 0.0)->Iterations(10)->Unit(benchmark::kMillisecond);
  return c;
}

}  // namespace bench
}  // namespace stereo_ga_pose
