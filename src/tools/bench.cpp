// bench: speed of the stages on the paper workload (40 individuals, 4 spheres, 24 + 24 points, 2 cameras)
// and whole frames. Google Benchmark by default; `bench --summary` prints one `name: value` line per
// headline figure (a contract: scripts read it) and the paper's figures beside ours; `--repeat N` runs the
// summary N times and prints each figure's median (shared VMs vary by tens of percent from run to run).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdarg>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <sstream>

#include "common.h"
#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/accuracy.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

using namespace stereo_ga_pose;

namespace
{
constexpr double kPaperCpuMsPerGeneration = 125.0;

// Where summary lines go: stdout, or (with --repeat) a list of (name, value text) per run.
std::vector<std::pair<std::string, std::string>>* g_lines = nullptr;

__attribute__((format(printf, 1, 2))) void emit(const char* fmt, ...)
{
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (!g_lines)
  {
    std::fputs(buf, stdout);
    std::fflush(stdout);
    return;
  }
  std::istringstream in(buf);
  std::string line;
  while (std::getline(in, line))
  {
    const std::size_t colon = line.find(": ");
    if (colon != std::string::npos)
    {
      g_lines->emplace_back(line.substr(0, colon), line.substr(colon + 2));
    }
  }
}
constexpr double kPaperFpgaMsPerGeneration = 0.159;

struct Scene
{
  ObjectModel model;
  std::unique_ptr<StereoRenderer> renderer;
  Pose truth;
  cv::Mat left, right;
  LabelImage labels[2];
  std::vector<Pose> population;  // a paper-sized population around and away from the truth

  Scene()
  {
    model = tools::loadModelOrDefault("");
    renderer = std::make_unique<StereoRenderer>(model, RenderOptions());
    std::mt19937_64 rng(11);
    truth = renderer->randomPose(rng, 0.5, 1.0, 45.0);
    renderer->render(truth, SceneExtras(), 5, &left, &right);
    labels[0] = classify(left, PixelOrder::BGR, model.colors);
    labels[1] = classify(right, PixelOrder::BGR, model.colors);
    population = randomPopulation(40, rng);
  }

  std::vector<Pose> randomPopulation(int n, std::mt19937_64& rng) const
  {
    std::normal_distribution<double> N(0.0, 1.0);
    std::vector<Pose> pop;
    for (int i = 0; i < n; ++i)
    {
      Pose p = truth;
      const double s = (i % 4 == 0) ? 0.003 : 0.05;  // a quarter near the optimum, as late generations are
      p.t += s * Eigen::Vector3d(N(rng), N(rng), N(rng));
      p.q = (Eigen::Quaterniond(Eigen::AngleAxisd(10 * s * N(rng), Eigen::Vector3d::UnitX())) * p.q).normalized();
      pop.push_back(p);
    }
    return pop;
  }
};

Scene& scene()
{
  static Scene s;
  return s;
}

StereoRig rig() { return scene().renderer->rig(); }

void BM_Classify640x480(benchmark::State& st)
{
  Scene& s = scene();
  const LabelClassifier classifier(s.model.colors);
  for (auto _ : st)
  {
    benchmark::DoNotOptimize(classifier.classify(s.left, PixelOrder::BGR));
  }
  st.counters["pixels_per_s"] = benchmark::Counter(640.0 * 480.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Classify640x480)->Unit(benchmark::kMillisecond);

void BM_Classify640x480Reference(benchmark::State& st)
{
  Scene& s = scene();
  for (auto _ : st)
  {
    benchmark::DoNotOptimize(classify(s.left, PixelOrder::BGR, s.model.colors));
  }
  st.counters["pixels_per_s"] = benchmark::Counter(640.0 * 480.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Classify640x480Reference)->Unit(benchmark::kMillisecond);

void BM_FitnessGeneration(benchmark::State& st, const std::string& backend_name, int population)
{
  Scene& s = scene();
  auto backend = makeBackend(namedBackend(backend_name));
  const EvaluationSetup setup = EvaluationSetup::build(s.model, rig());
  backend->configure(setup);
  backend->upload(s.labels[0], s.labels[1]);
  std::mt19937_64 rng(3);
  const std::vector<Pose> pop = s.randomPopulation(population, rng);
  std::vector<StereoCounts> counts;
  for (auto _ : st)
  {
    backend->evaluate(pop, counts);
    benchmark::DoNotOptimize(counts.data());
  }
  st.counters["points_per_s"] = benchmark::Counter(static_cast<double>(population) * 2 * setup.pointsPerCamera(),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Frame(benchmark::State& st, const EstimatorParams& params)
{
  Scene& s = scene();
  const auto estp = makePoseEstimator(s.model, rig(), params);
  PoseEstimator& est = *estp;
  for (auto _ : st)
  {
    est.reset();
    benchmark::DoNotOptimize(est.estimate(s.left, s.right, PixelOrder::BGR));
  }
}

double msPerCall(const std::function<void()>& f, double min_seconds)
{
  using C = std::chrono::steady_clock;
  f();  // warm-up
  int n = 0;
  const auto t0 = C::now();
  double el = 0.0;
  do
  {
    f();
    ++n;
    el = std::chrono::duration<double>(C::now() - t0).count();
  } while (el < min_seconds);
  return 1000.0 * el / n;
}

// Cold starts at the defaults on random pairs (the accuracy tool's scenes, seed 7): the median the speed
// target is about (one bench scene can be easy or hard), with where the time goes and how many succeed.
struct RandomPairs
{
  std::vector<cv::Mat> ls, rs;
  std::vector<Pose> truths;
};

const RandomPairs& randomPairs(Scene& s, int pairs)
{
  static RandomPairs p;
  if (p.truths.empty())
  {
    std::mt19937_64 rng(7);
    for (int i = 0; i < pairs; ++i)
    {
      p.truths.push_back(s.renderer->randomPose(rng, 0.5, 1.0, 45.0));
      cv::Mat l, r;
      s.renderer->render(p.truths.back(), s.renderer->randomExtras(p.truths.back(), rng), 7000 + i, &l, &r);
      p.ls.push_back(l);
      p.rs.push_back(r);
    }
  }
  return p;
}

void BM_FrameColdRandom(benchmark::State& st)
{
  Scene& s = scene();
  const RandomPairs& p = randomPairs(s, 24);
  const auto estp = makePoseEstimator(s.model, rig(), EstimatorParams());
  PoseEstimator& est = *estp;
  std::size_t i = 0;
  for (auto _ : st)
  {
    est.reset();
    benchmark::DoNotOptimize(est.estimate(p.ls[i], p.rs[i], PixelOrder::BGR));
    i = (i + 1) % p.truths.size();
  }
}

void coldRandomFrames(Scene& s, int pairs)
{
  const RandomPairs& p = randomPairs(s, pairs);
  const std::vector<cv::Mat>&ls = p.ls, &rs = p.rs;
  const std::vector<Pose>& truths = p.truths;
  const auto estp = makePoseEstimator(s.model, rig(), EstimatorParams());
  PoseEstimator& est = *estp;
  std::vector<double> total, cls, search;
  int ok = 0;
  for (int rep = 0; rep < 3; ++rep)
  {
    for (int i = 0; i < pairs; ++i)
    {
      est.reset();
      const PoseEstimate e = est.estimate(ls[i], rs[i], PixelOrder::BGR);
      total.push_back(e.timing.total_ms);
      cls.push_back(e.timing.classify_ms);
      search.push_back(e.timing.search_ms);
      if (rep == 0)
      {
        ok += e.valid && (e.pose.t - truths[i].t).norm() <= 0.01 &&
              rotationDistance(e.pose.q, truths[i].q) * 180.0 / M_PI <= 5.0;
      }
    }
  }
  emit("frame_ms_cold_random_median: %.3f\n", median(total));
  emit("frame_ms_cold_random_classify_median: %.3f\n", median(cls));
  emit("frame_ms_cold_random_search_median: %.3f\n", median(search));
  std::sort(total.begin(), total.end());
  emit("frame_ms_cold_random_p90: %.3f\n", total[static_cast<std::size_t>(0.9 * (total.size() - 1))]);
  emit("cold_random_success_fraction: %.3f\n", static_cast<double>(ok) / pairs);
}

int summary()
{
  Scene& s = scene();
  const EvaluationSetup setup = EvaluationSetup::build(s.model, rig());
  const LabelClassifier classifier(s.model.colors);
  emit("classify_ms_640x480: %.4f\n", msPerCall([&] { classifier.classify(s.left, PixelOrder::BGR); }, 1.0));
  emit("classify_ms_640x480_reference: %.4f\n",
       msPerCall([&] { classify(s.left, PixelOrder::BGR, s.model.colors); }, 1.0));
  // The narrower kernels this CPU can also run (what a machine without AVX-512, or without AVX2, gets).
  emit("cpu_simd_level: %s\n", simdLevelName(cpuSimdLevel()));
  for (SimdLevel level : {SimdLevel::kAvx2, SimdLevel::kScalar})
  {
    if (usableSimdLevel(level) != level || level == cpuSimdLevel())
    {
      continue;
    }
    const LabelClassifier narrow(s.model.colors, level);
    emit("classify_ms_640x480_%s: %.4f\n", simdLevelName(level),
         msPerCall([&] { narrow.classify(s.left, PixelOrder::BGR); }, 0.5));
    CpuFastBackend be(1, level);
    be.configure(setup);
    be.upload(s.labels[0], s.labels[1]);
    std::vector<StereoCounts> counts;
    emit("fitness_us_per_generation_paper_%s: %.3f\n", simdLevelName(level),
         1000.0 * msPerCall([&] { be.evaluate(s.population, counts); }, 0.5));
  }
  // The coarse search levels' label dilation (radius 12 and 4, every colour at once).
  for (int radius : {12, 4})
  {
    emit("dilate_ms_640x480_r%d: %.4f\n", radius,
         msPerCall([&] { dilateLabels(s.labels[0], radius, static_cast<int>(s.model.colors.size())); }, 0.5));
  }
  for (const std::string& name : hostBackends())
  {
    auto backend = makeBackend(namedBackend(name));
    backend->configure(setup);
    backend->upload(s.labels[0], s.labels[1]);
    std::vector<StereoCounts> counts;
    const double ms = msPerCall([&] { backend->evaluate(s.population, counts); }, 1.0);
    const std::string suffix = name == "cpu" ? "" : "_" + name;
    emit("fitness_us_per_generation_paper%s: %.3f\n", suffix.c_str(), 1000.0 * ms);
    emit("points_per_s_per_core%s: %.4g\n", suffix.c_str(),
         s.population.size() * 2.0 * setup.pointsPerCamera() / (ms / 1000.0));
    emit("speedup_vs_paper_cpu%s: %.1f\n", suffix.c_str(), kPaperCpuMsPerGeneration / ms);
    emit("speedup_vs_paper_fpga%s: %.2f\n", suffix.c_str(), kPaperFpgaMsPerGeneration / ms);
  }
  // OpenCL (PoCL on this machine's CPU): per generation, split into transfer and kernel time.
  try
  {
    BackendOptions o;
    o.name = "opencl";
    auto ocl = makeBackend(o);
    ocl->configure(setup);
    ocl->upload(s.labels[0], s.labels[1]);
    std::vector<StereoCounts> counts;
    const double ms = msPerCall([&] { ocl->evaluate(s.population, counts); }, 1.0);
    DeviceTiming t;
    ocl->deviceTiming(&t);
    emit("fitness_us_per_generation_paper_opencl: %.3f\n", 1000.0 * ms);
    emit("opencl_transfer_us: %.3f\nopencl_compute_us: %.3f\n", 1000.0 * t.transfer_ms, 1000.0 * t.compute_ms);
  }
  catch (const std::exception& e)
  {
    emit("fitness_us_per_generation_paper_opencl: nan\n");
    std::fprintf(stderr, "bench: opencl not measured: %s\n", e.what());
  }
  // Growth with population and with points per area (fast backend).
  for (int pop : {400, 4000})
  {
    auto backend = makeBackend(namedBackend("cpu"));
    backend->configure(setup);
    backend->upload(s.labels[0], s.labels[1]);
    std::mt19937_64 rng(4);
    const std::vector<Pose> poses = s.randomPopulation(pop, rng);
    std::vector<StereoCounts> counts;
    emit("fitness_us_per_generation_pop%d: %.3f\n", pop,
         1000.0 * msPerCall([&] { backend->evaluate(poses, counts); }, 1.0));
    if (pop >= static_cast<int>(CpuFastBackend::kMinParallel))
    {
      // The same on one thread: what the pool gains on this machine's cores.
      CpuFastBackend one(1);
      one.configure(setup);
      one.upload(s.labels[0], s.labels[1]);
      emit("fitness_us_per_generation_pop%d_one_thread: %.3f\n", pop,
           1000.0 * msPerCall([&] { one.evaluate(poses, counts); }, 1.0));
    }
  }
  {
    ObjectModel dense = s.model;
    dense.sampling.inner_points = dense.sampling.outer_points = 96;
    auto backend = makeBackend(namedBackend("cpu"));
    backend->configure(EvaluationSetup::build(dense, rig()));
    backend->upload(s.labels[0], s.labels[1]);
    std::vector<StereoCounts> counts;
    emit("fitness_us_per_generation_paper_96_points: %.3f\n",
         1000.0 * msPerCall([&] { backend->evaluate(s.population, counts); }, 1.0));
  }
  {
    // Tracked frames: a moving sequence played forth and back (no jumps), the population carried over.
    EstimatorParams p;
    p.tracking.enabled = true;
    const auto estp = makePoseEstimator(s.model, rig(), p);
    PoseEstimator& est = *estp;
    const std::vector<Pose> seq = s.renderer->movingSequence(30, 30.0, 8);
    std::vector<cv::Mat> ls, rs;
    for (const Pose& pose : seq)
    {
      cv::Mat l, r;
      s.renderer->render(pose, SceneExtras(), 1, &l, &r);
      ls.push_back(l);
      rs.push_back(r);
    }
    std::vector<double> ms;
    int valid = 0;
    const int n = static_cast<int>(seq.size()), period = 2 * n - 2;
    for (int k = 0; k < 300; ++k)
    {
      const int i = k % period < n ? k % period : period - k % period;
      const PoseEstimate e = est.estimate(ls[i], rs[i], PixelOrder::BGR);
      if (k > 0)
      {
        ms.push_back(e.timing.total_ms);
        valid += e.valid;
      }
    }
    std::sort(ms.begin(), ms.end());
    emit("frame_ms_tracking: %.3f\n", ms[ms.size() / 2]);
    emit("frame_ms_tracking_p99: %.3f\n", ms[static_cast<std::size_t>(0.99 * (ms.size() - 1))]);
    emit("tracking_valid_fraction: %.3f\n", static_cast<double>(valid) / ms.size());
  }
  const auto frame = [&](const EstimatorParams& p)
  {
    const auto estp = makePoseEstimator(s.model, rig(), p);
    PoseEstimator& est = *estp;
    return msPerCall(
        [&]
        {
          est.reset();
          est.estimate(s.left, s.right, PixelOrder::BGR);
        },
        3.0);
  };
  emit("frame_ms_paper_preset: %.3f\n", frame(EstimatorParams::paperPreset()));
  emit("frame_ms_defaults: %.3f\n", frame(EstimatorParams()));
  coldRandomFrames(s, 24);
  emit("paper_cpu_ms_per_generation: %.3f\n", kPaperCpuMsPerGeneration);
  emit("paper_fpga_ms_per_generation: %.3f\n", kPaperFpgaMsPerGeneration);
  return 0;
}
}  // namespace

// The summary `runs` times; each figure's median over the runs (text figures: the first run's), in order.
int repeatedSummary(int runs)
{
  std::vector<std::vector<std::pair<std::string, std::string>>> all(runs);
  for (int r = 0; r < runs; ++r)
  {
    g_lines = &all[r];
    const int rc = summary();
    if (rc != 0)
    {
      return rc;
    }
  }
  g_lines = nullptr;
  std::map<std::string, std::vector<std::pair<double, std::string>>> values;
  for (const auto& run : all)
  {
    for (const auto& [name, text] : run)
    {
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      values[name].emplace_back(end != text.c_str() ? v : 0.0, text);
    }
  }
  std::printf("summary_runs: %d\n", runs);
  for (const auto& [name, text] : all[0])
  {
    auto v = values[name];
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::printf("%s: %s\n", name.c_str(), v[v.size() / 2].second.c_str());
  }
  return 0;
}

int main(int argc, char** argv)
{
  bool want_summary = false;
  int repeat = 1;
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "--summary") == 0)
    {
      want_summary = true;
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
  }
  if (want_summary)
  {
    try
    {
      return repeat > 1 ? repeatedSummary(repeat) : summary();
    }
    catch (const std::exception& e)
    {
      std::cerr << "bench: error: " << e.what() << std::endl;
      return tools::kBadInput;
    }
  }
  for (const std::string& name : hostBackends())
  {
    for (int pop : {40, 400, 4000})
    {
      benchmark::RegisterBenchmark(("BM_FitnessGeneration/" + name + "/" + std::to_string(pop)).c_str(),
                                   BM_FitnessGeneration, name, pop)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  benchmark::RegisterBenchmark("BM_Frame/paper_preset", BM_Frame, EstimatorParams::paperPreset())
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Frame/defaults", BM_Frame, EstimatorParams())->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_FrameColdRandom/defaults", BM_FrameColdRandom)->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
