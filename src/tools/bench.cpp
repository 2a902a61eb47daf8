// bench: speed of the stages on the paper workload (40 individuals, 4 spheres, 24 + 24 points, 2 cameras) and
// of whole frames, as Google Benchmark cases. `bench` runs them with Google Benchmark's own output and flags;
// `bench --summary` runs the same cases and prints one `name: value` line per headline figure (a contract:
// scripts read it) with the paper's figures beside ours; `--repeat N` repeats each case N times and prints
// the medians (shared VMs vary by tens of percent from run to run); `--summary --quick` is a smoke run of the same
// code with a few iterations per case (sanitizer builds), whose figures mean nothing.
#include <benchmark/benchmark.h>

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
#include "stereo_ga_pose/core/refinement.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/accuracy.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

using namespace stereo_ga_pose;

namespace
{
constexpr double kPaperCpuMsPerGeneration = 125.0;
constexpr double kPaperFpgaMsPerGeneration = 0.159;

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
  const std::vector<Pose> seq = s.renderer->movingSequence(30, 30.0, 8);
  std::vector<cv::Mat> ls, rs;
  for (const Pose& pose : seq)
  {
    cv::Mat l, r;
    s.renderer->render(pose, SceneExtras(), 1, &l, &r);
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
      ok += e.valid && (e.pose.t - truths[i].t).norm() <= 0.01 &&
            rotationDistance(e.pose.q, truths[i].q) * 180.0 / M_PI <= 5.0;
    }
    i = (i + 1) % kPairs;
  }
  st.counters["median_ms"] = median(total);
  st.counters["classify_median_ms"] = median(cls);
  st.counters["search_median_ms"] = median(search);
  st.counters["p90_ms"] = percentile(total, 0.9);
  st.counters["success_fraction"] = static_cast<double>(ok) / std::max(1, first_round);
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

// The cases, registered in main so the summary can set repetitions; `lines` maps each to its summary keys.
struct Case
{
  std::string name;
  benchmark::internal::Benchmark* bm;
};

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
  add("BM_Refine/centroids", BM_Refine, false)->Unit(benchmark::kMillisecond);
  add("BM_FrameTracking", BM_FrameTracking, "cpu")->Iterations(300)->Unit(benchmark::kMillisecond);
  add("BM_Frame/paper_preset", BM_Frame, EstimatorParams::paperPreset(), "cpu")->Unit(benchmark::kMillisecond);
  add("BM_Frame/defaults", BM_Frame, EstimatorParams(), "cpu")->Unit(benchmark::kMillisecond);
  // The same frames on every other backend of this build (the devices: when they start here).
  for (const BackendInfo& b : listBackends())
  {
    if (!b.built || b.name == "cpu" || b.name == "xrt" || b.name == "xrt_ga")
    {
      continue;
    }
    add("BM_Frame/defaults_" + b.name, BM_Frame, EstimatorParams(), b.name)->Unit(benchmark::kMillisecond);
    add("BM_FrameTracking/" + b.name, BM_FrameTracking, b.name)->Iterations(60)->Unit(benchmark::kMillisecond);
  }
  for (const char* name : {"cpu", "opencl_ga", "hls_ga_csim"})
  {
    add(std::string("BM_GaGeneration/") + name, BM_GaGeneration, std::string(name))->Unit(benchmark::kMillisecond);
  }
  add("BM_FrameColdRandom/defaults", BM_FrameColdRandom)->Iterations(72)->Unit(benchmark::kMillisecond);
  add("BM_FrameNoMarker/default_budget", BM_FrameNoMarker, -1.0)->Iterations(20)->Unit(benchmark::kMillisecond);
  add("BM_FrameNoMarker/unbudgeted", BM_FrameNoMarker, 0.0)->Iterations(10)->Unit(benchmark::kMillisecond);
  return c;
}

// Collects what Google Benchmark measured: per case, the time per iteration in its unit and its counters
// (the median aggregate when repeated).
class Collector : public benchmark::BenchmarkReporter
{
 public:
  struct Figure
  {
    double time = 0.0;
    std::map<std::string, double> counters;
    bool ok = false;
  };
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>& runs) override
  {
    for (const Run& r : runs)
    {
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "median")
      {
        continue;
      }
      // The registered name, without the /min_time: and /repeats: suffixes Google Benchmark appends.
      const std::string name = r.run_name.function_name + (r.run_name.args.empty() ? "" : "/" + r.run_name.args);
      Figure& f = figures[name];
      f.ok = !r.error_occurred;
      if (!f.ok)
      {
        errors[name] = r.error_message;
        continue;
      }
      f.time = r.GetAdjustedRealTime();
      for (const auto& [k, c] : r.counters)
      {
        f.counters[k] = c.value;
      }
    }
  }
  std::map<std::string, Figure> figures;
  std::map<std::string, std::string> errors;
};

// `quick`: a smoke run of the same code (sanitizer builds); its figures mean nothing.
int summary(std::vector<Case>& cases, int repeat, bool quick)
{
  for (Case& c : cases)
  {
    c.bm->Repetitions(repeat)->ReportAggregatesOnly(repeat > 1);
    // Cases with a fixed iteration count (a frame sequence, the 24 random pairs, the no-marker frame) keep it.
    const bool counted = c.name.rfind("BM_FrameTracking", 0) == 0 || c.name.rfind("BM_FrameColdRandom", 0) == 0 ||
                         c.name.rfind("BM_FrameNoMarker", 0) == 0;
    if (quick)
    {
      c.bm->Iterations(c.name.rfind("BM_FrameColdRandom", 0) == 0 ? 24 : 3);
    }
    else if (!counted)
    {
      c.bm->MinTime(c.name.rfind("BM_Frame/", 0) == 0 ? 2.0 : 0.5);
    }
  }
  Collector col;
  benchmark::RunSpecifiedBenchmarks(&col,
                                    "BM_Classify|BM_Dilate|BM_FitnessGeneration/[a-z_]+/40/|"
                                    "BM_FitnessGeneration/cpu/|BM_FitnessKernel|BM_FitnessRaw|BM_Refine|BM_Frame|"
                                    "BM_GaGeneration");
  const auto fig = [&](const std::string& name) -> const Collector::Figure*
  {
    const auto it = col.figures.find(name);
    return it != col.figures.end() && it->second.ok ? &it->second : nullptr;
  };
  const auto line = [&](const std::string& key, const Collector::Figure* f, double value, const char* fmt)
  {
    std::printf("%s: ", key.c_str());
    if (f)
    {
      std::printf(fmt, value);
    }
    else
    {
      std::printf("nan");
    }
    std::printf("\n");
  };
  const auto time = [&](const std::string& key, const std::string& name, const char* fmt = "%.4f")
  {
    const auto* f = fig(name);
    line(key, f, f ? f->time : 0.0, fmt);
  };
  const auto counter =
      [&](const std::string& key, const std::string& name, const std::string& c, const char* fmt = "%.3f")
  {
    const auto* f = fig(name);
    line(key, f && f->counters.count(c) ? f : nullptr, f && f->counters.count(c) ? f->counters.at(c) : 0.0, fmt);
  };
  if (repeat > 1)
  {
    std::printf("summary_runs: %d\n", repeat);
  }
  time("classify_ms_640x480", "BM_Classify640x480");
  time("classify_ms_640x480_reference", "BM_Classify640x480Reference");
  std::printf("cpu_simd_level: %s\n", simdLevelName(cpuSimdLevel()));
  for (const char* level : {"avx2", "neon", "scalar"})
  {
    if (col.figures.count(std::string("BM_Classify640x480/") + level))
    {
      time(std::string("classify_ms_640x480_") + level, std::string("BM_Classify640x480/") + level);
      time(std::string("fitness_us_per_generation_paper_") + level, std::string("BM_FitnessKernel/") + level + "/40",
           "%.3f");
      time(std::string("fitness_us_per_generation_paper_raw_") + level, std::string("BM_FitnessRaw/") + level + "/40",
           "%.3f");
    }
  }
  time("dilate_ms_640x480_r12", "BM_Dilate640x480/12");
  time("dilate_ms_640x480_r4", "BM_Dilate640x480/4");
  for (const std::string& name : hostBackends())
  {
    const std::string suffix = name == "cpu" ? "" : "_" + name;
    const auto* f = fig("BM_FitnessGeneration/" + name + "/40");
    const double us = f ? f->time : 0.0;
    line("fitness_us_per_generation_paper" + suffix, f, us, "%.3f");
    counter("points_per_s_per_core" + suffix, "BM_FitnessGeneration/" + name + "/40", "points_per_s", "%.4g");
    line("speedup_vs_paper_cpu" + suffix, f, 1000.0 * kPaperCpuMsPerGeneration / us, "%.1f");
    line("speedup_vs_paper_fpga" + suffix, f, 1000.0 * kPaperFpgaMsPerGeneration / us, "%.2f");
  }
  time("fitness_us_per_generation_paper_raw", "BM_FitnessRaw/cpu/40", "%.3f");
  {
    const auto* raw = fig("BM_FitnessRaw/cpu/40");
    const auto* rect = fig("BM_FitnessGeneration/cpu/40");
    if (raw && rect)
    {
      line("fitness_raw_over_rectified", raw, raw->time / rect->time, "%.3f");
    }
  }
  time("fitness_us_per_generation_paper_opencl", "BM_FitnessGeneration/opencl/40", "%.3f");
  counter("opencl_transfer_us", "BM_FitnessGeneration/opencl/40", "transfer_us");
  counter("opencl_compute_us", "BM_FitnessGeneration/opencl/40", "compute_us");
  if (col.errors.count("BM_FitnessGeneration/opencl/40"))
  {
    std::fprintf(stderr, "bench: opencl not measured: %s\n", col.errors["BM_FitnessGeneration/opencl/40"].c_str());
  }
  time("fitness_us_per_generation_pop400", "BM_FitnessGeneration/cpu/400", "%.3f");
  time("fitness_us_per_generation_pop4000", "BM_FitnessGeneration/cpu/4000", "%.3f");
  time("fitness_us_per_generation_pop4000_one_thread", "BM_FitnessKernel/one_thread/4000", "%.3f");
  time("fitness_us_per_generation_paper_96_points", "BM_FitnessKernel/96_points/40", "%.3f");
  counter("frame_ms_tracking", "BM_FrameTracking", "median_ms");
  counter("frame_ms_tracking_p99", "BM_FrameTracking", "p99_ms");
  counter("tracking_valid_fraction", "BM_FrameTracking", "valid_fraction");
  time("frame_ms_paper_preset", "BM_Frame/paper_preset", "%.3f");
  time("frame_ms_defaults", "BM_Frame/defaults", "%.3f");
  time("refine_ms", "BM_Refine", "%.4f");
  time("refine_ms_centroids", "BM_Refine/centroids", "%.4f");
  // Each backend on the same frames, one run: frame time, tracking, host<->device transfers.
  counter("transfers_per_frame_cpu", "BM_Frame/defaults", "transfers_per_frame", "%.1f");
  counter("transfers_per_frame_tracking_cpu", "BM_FrameTracking", "transfers_per_frame", "%.1f");
  for (const BackendInfo& b : listBackends())
  {
    if (!b.built || b.name == "cpu" || b.name == "xrt" || b.name == "xrt_ga")
    {
      continue;
    }
    time("frame_ms_defaults_" + b.name, "BM_Frame/defaults_" + b.name, "%.3f");
    counter("frame_ms_tracking_" + b.name, "BM_FrameTracking/" + b.name, "median_ms");
    counter("transfers_per_frame_" + b.name, "BM_Frame/defaults_" + b.name, "transfers_per_frame", "%.1f");
    counter("transfers_per_frame_tracking_" + b.name, "BM_FrameTracking/" + b.name, "transfers_per_frame", "%.1f");
  }
  // A whole GA generation (breed, score, rank) of the paper workload: the host GA, and the device GA (whose
  // key the issue names fitness_us_per_generation_paper_opencl_ga).
  counter("ga_us_per_generation_paper_cpu", "BM_GaGeneration/cpu", "us_per_generation");
  counter("fitness_us_per_generation_paper_opencl_ga", "BM_GaGeneration/opencl_ga", "us_per_generation");
  counter("ga_us_per_generation_paper_hls_ga_csim", "BM_GaGeneration/hls_ga_csim", "us_per_generation");
  counter("frame_ms_cold_random_median", "BM_FrameColdRandom/defaults", "median_ms");
  counter("frame_ms_cold_random_classify_median", "BM_FrameColdRandom/defaults", "classify_median_ms");
  counter("frame_ms_cold_random_search_median", "BM_FrameColdRandom/defaults", "search_median_ms");
  counter("frame_ms_cold_random_p90", "BM_FrameColdRandom/defaults", "p90_ms");
  counter("cold_random_success_fraction", "BM_FrameColdRandom/defaults", "success_fraction");
  // ga.max_frame_ms: what a frame without the marker costs with the default budget and without one.
  std::printf("max_frame_ms_default: %.1f\n", EstimatorParams().ga.max_frame_ms);
  counter("frame_ms_no_marker_median", "BM_FrameNoMarker/default_budget", "median_ms");
  counter("frame_ms_no_marker_max", "BM_FrameNoMarker/default_budget", "max_ms");
  counter("frame_ms_no_marker_unbudgeted_median", "BM_FrameNoMarker/unbudgeted", "median_ms");
  std::printf("paper_cpu_ms_per_generation: %.3f\n", kPaperCpuMsPerGeneration);
  std::printf("paper_fpga_ms_per_generation: %.3f\n", kPaperFpgaMsPerGeneration);
  return 0;
}
}  // namespace

// --probe: one kernel, nothing else, for counting its instructions under an emulator (scripts/arm64_insn_count.sh
// runs it under qemu-aarch64 with the code of the two libraries below logged): `count` classifications of a
// 640x480 frame, or `count` paper generations (40 poses, 24 + 24 points) at one SIMD level. No renderer, no
// reference classification: what runs inside those libraries is the kernel, its setup and the classifier's
// tables, and a run with count 0 gives that setup to subtract. --probe-ranges prints the libraries' code.
int probeRanges()
{
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);)
  {
    if (line.find(" r-xp ") != std::string::npos &&
        (line.find("libstereo_ga_pose_core.so") != std::string::npos ||
         line.find("libstereo_ga_pose_backend_cpu.so") != std::string::npos))
    {
      const std::size_t dash = line.find('-'), space = line.find(' ');
      const unsigned long long lo = std::stoull(line.substr(0, dash), nullptr, 16),
                               hi = std::stoull(line.substr(dash + 1, space - dash - 1), nullptr, 16);
      std::printf("0x%llx..0x%llx\n", lo, hi - 1);
    }
  }
  return 0;
}

int probe(const std::string& what, const std::string& level_name, int count)
{
  SimdLevel level = SimdLevel::kBest;
  for (SimdLevel l : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    level = level_name == simdLevelName(l) ? l : level;
  }
  if (level == SimdLevel::kBest || usableSimdLevel(level) != level)
  {
    std::cerr << "bench: error: --probe level '" << level_name << "' is not a level this CPU has (it has "
              << simdLevelName(cpuSimdLevel()) << " and scalar)" << std::endl;
    return tools::kBadInput;
  }
  const ObjectModel model = tools::loadModelOrDefault("");
  if (what == "classify")
  {
    cv::Mat img(480, 640, CV_8UC3);
    cv::RNG rng(7);
    rng.fill(img, cv::RNG::UNIFORM, 0, 256);
    const LabelClassifier classifier(model.colors, level);
    for (int i = 0; i < count; ++i)
    {
      benchmark::DoNotOptimize(classifier.classify(img, PixelOrder::BGR));
    }
    std::printf("probe: classify %s, %d frames of 640x480\n", simdLevelName(level), count);
    return 0;
  }
  if (what != "fitness")
  {
    std::cerr << "bench: error: --probe '" << what << "': expected classify or fitness" << std::endl;
    return tools::kBadInput;
  }
  // The bench scene's rig and pose, with label images of filled discs where the balls project.
  const StereoRenderer renderer(model, RenderOptions());
  std::mt19937_64 rng(11);
  const Pose truth = renderer.randomPose(rng, 0.5, 1.0, 45.0);
  const StereoRig r = renderer.rig();
  const EvaluationSetup setup = EvaluationSetup::build(model, r);
  LabelImage labels[2];
  for (int cam = 0; cam < 2; ++cam)
  {
    labels[cam].bits = cv::Mat::zeros(480, 640, CV_8UC1);
    for (const auto& sp : setup.spheres)
    {
      Eigen::Vector2d uv;
      double rx = 0, ry = 0;
      if (r.projectSphere(cam, truth.apply(sp.center), sp.radius, &uv, &rx, &ry))
      {
        cv::ellipse(labels[cam].bits, cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y())),
                    cv::Size(static_cast<int>(rx), static_cast<int>(ry)), 0, 0, 360, cv::Scalar(sp.color_bit),
                    cv::FILLED);
      }
    }
  }
  const std::vector<Pose> pop = populationAround(truth, 40, rng);
  CpuFastBackend be(1, level);
  be.configure(setup);
  be.upload(labels[0], labels[1]);
  std::vector<StereoCounts> counts;
  for (int i = 0; i < count; ++i)
  {
    be.evaluate(pop, counts);
    benchmark::DoNotOptimize(counts.data());
  }
  std::printf("probe: fitness %s, %d generations of 40 poses, %d points per camera\n", simdLevelName(level), count,
              setup.pointsPerCamera());
  return 0;
}

int main(int argc, char** argv)
{
  bool want_summary = false, quick = false;
  int repeat = 1;
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "--summary") == 0)
    {
      want_summary = true;
    }
    else if (std::strcmp(argv[i], "--quick") == 0)
    {
      quick = true;
    }
    else if (std::strcmp(argv[i], "--probe-ranges") == 0)
    {
      return probeRanges();
    }
    else if (std::strcmp(argv[i], "--probe") == 0)
    {
      if (i + 3 >= argc)
      {
        std::cerr << "bench: error: --probe needs KERNEL LEVEL COUNT (classify|fitness, scalar|avx2|avx512|neon, n)"
                  << std::endl;
        return tools::kBadInput;
      }
      try
      {
        return probe(argv[i + 1], argv[i + 2], std::max(0, std::atoi(argv[i + 3])));
      }
      catch (const std::exception& e)
      {
        std::cerr << "bench: error: " << e.what() << std::endl;
        return tools::kBadInput;
      }
    }
    else if (std::strcmp(argv[i], "--repeat") == 0)
    {
      repeat = i + 1 < argc ? std::atoi(argv[++i]) : 0;
      if (repeat < 1 || repeat > 99)
      {
        std::cerr << "bench: error: --repeat needs a count from 1 to 99" << std::endl;
        return tools::kBadInput;
      }
      want_summary = true;
    }
    else
    {
      rest.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(rest.size());
  try
  {
    std::vector<Case> cases = registerCases();
    benchmark::Initialize(&n, rest.data());
    if (want_summary)
    {
      return summary(cases, repeat, quick);
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
  }
  catch (const std::exception& e)
  {
    std::cerr << "bench: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }
  return 0;
}
