#include "bench_summary.h"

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

namespace stereo_ga_pose
{
namespace bench
{
namespace
{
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
}  // namespace

int summary(std::vector<Case>& cases, int repeat, bool quick, bool all)
{
  // Each timed case runs `runs` times (0.05 s each, a frame case 0.2 s; --all: 0.5 s and 2 s) and its line is the
  // median of those runs' time per iteration: the figure Google Benchmark prints as the `_median` aggregate of
  // `bench --benchmark_filter=CASE --benchmark_repetitions=3`. Cases with a fixed iteration count (a frame sequence,
  // the random pairs, the no-marker frame) run once (--repeat N: N times) and report their own per-frame medians.
  const int runs = repeat > 0 ? repeat : 3;
  for (Case& c : cases)
  {
    const bool counted = c.name.rfind("BM_FrameTracking", 0) == 0 || c.name.rfind("BM_FrameColdRandom", 0) == 0 ||
                         c.name.rfind("BM_FrameColdIndependent", 0) == 0 || c.name.rfind("BM_FrameNoMarker", 0) == 0;
    const int n = counted && repeat == 0 ? 1 : runs;
    c.bm->Repetitions(n)->ReportAggregatesOnly(n > 1);
    if (quick)
    {
      c.bm->Iterations(c.name.rfind("BM_FrameColdRandom", 0) == 0 ? 24 : 3);
    }
    else if (!counted)
    {
      const bool frame = c.name.rfind("BM_Frame/", 0) == 0;
      c.bm->MinTime(all ? (frame ? 2.0 : 0.5) : (frame ? 0.2 : 0.05));
    }
  }
  Collector col;
  benchmark::RunSpecifiedBenchmarks(&col,
                                    "BM_Classify|BM_Dilate|BM_FitnessGeneration/[a-z_]+/40/|"
                                    "BM_FitnessGeneration/cpu/|BM_FitnessKernel|BM_FitnessRaw|BM_Refine|BM_Frame|"
                                    "BM_GaGeneration|BM_ServoUpdate");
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
  if (runs > 1)
  {
    std::printf("summary_runs: %d\n", runs);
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
  time("frame_ms_defaults_ga", "BM_Frame/defaults_ga", "%.3f");  // the GA's frame (search.seed_stop off)
  time("refine_ms", "BM_Refine", "%.4f");
  time("refine_ms_centroids", "BM_Refine/centroids", "%.4f");
  // Each backend on the same frames, one run: the GA's frame time (search.seed_stop off), tracking, host<->device
  // transfers.
  counter("transfers_per_frame_cpu", "BM_Frame/defaults_ga", "transfers_per_frame", "%.1f");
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
  // key is fitness_us_per_generation_paper_opencl_ga).
  counter("ga_us_per_generation_paper_cpu", "BM_GaGeneration/cpu", "us_per_generation");
  counter("fitness_us_per_generation_paper_opencl_ga", "BM_GaGeneration/opencl_ga", "us_per_generation");
  counter("ga_us_per_generation_paper_hls_ga_csim", "BM_GaGeneration/hls_ga_csim", "us_per_generation");
  counter("frame_ms_cold_random_median", "BM_FrameColdRandom/defaults", "median_ms");
  counter("frame_ms_cold_random_classify_median", "BM_FrameColdRandom/defaults", "classify_median_ms");
  counter("frame_ms_cold_random_search_median", "BM_FrameColdRandom/defaults", "search_median_ms");
  counter("frame_ms_cold_random_p90", "BM_FrameColdRandom/defaults", "p90_ms");
  counter("cold_random_success_fraction", "BM_FrameColdRandom/defaults", "success_fraction");
  // The same on images from another renderer (POV-Ray, noise, JPEG): nan where POV-Ray is missing.
  counter("frame_ms_cold_independent_median", "BM_FrameColdIndependent/defaults", "median_ms");
  counter("frame_ms_cold_independent_p90", "BM_FrameColdIndependent/defaults", "p90_ms");
  counter("cold_independent_success_fraction", "BM_FrameColdIndependent/defaults", "success_fraction");
  counter("cold_independent_seed_fraction", "BM_FrameColdIndependent/defaults", "seed_fraction");
  counter("cold_independent_attempts_mean", "BM_FrameColdIndependent/defaults", "attempts_mean");
  counter("cold_independent_median_error_mm", "BM_FrameColdIndependent/defaults", "median_error_mm");
  if (col.errors.count("BM_FrameColdIndependent/defaults"))
  {
    std::fprintf(stderr, "bench: %s\n", col.errors["BM_FrameColdIndependent/defaults"].c_str());
  }
  // ga.max_frame_ms: what a frame without the marker costs with the default budget and without one.
  std::printf("max_frame_ms_default: %.1f\n", EstimatorParams().ga.max_frame_ms);
  counter("frame_ms_no_marker_median", "BM_FrameNoMarker/default_budget", "median_ms");
  counter("frame_ms_no_marker_max", "BM_FrameNoMarker/default_budget", "max_ms");
  counter("frame_ms_no_marker_unbudgeted_median", "BM_FrameNoMarker/unbudgeted", "median_ms");
  time("servo_us_per_update", "BM_ServoUpdate", "%.2f");  // nan in a build without ViSP
  std::printf("paper_cpu_ms_per_generation: %.3f\n", kPaperCpuMsPerGeneration);
  std::printf("paper_fpga_ms_per_generation: %.3f\n", kPaperFpgaMsPerGeneration);
  return 0;
}

}  // namespace bench
}  // namespace stereo_ga_pose
