// The pluggable fitness backend: takes one frame's label images once (upload), then scores whole
// populations (evaluate) as integer counts. The genetic search never knows which backend runs.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/evaluation.h"

namespace stereo_ga_pose
{
/// Timing of the last evaluate() of a device backend (bench, diagnostics).
struct DeviceTiming
{
  double transfer_ms = 0.0;  // poses in, counts out
  double compute_ms = 0.0;   // kernel
};

/// A genome: six integer genes (x, y, z, n1, n2, n3) over a search space (GeneticSearch).
using Genome = std::array<std::uint32_t, 6>;
/// A search space packed as kernel/sgp_ga.h reads it: lo[6], hi[6], 1 for frustum mode.
using PackedSpace = std::array<double, 13>;

/// One level of a genetic search as a device GA runs it: the labels it scores on, its space, its length.
struct GaLevelRequest
{
  const LabelImage* left = nullptr;
  const LabelImage* right = nullptr;
  std::uint64_t labels_id = 0;  // which images (StereoLabels::id): uploaded when it changes
  PackedSpace space{};
  int generations = 0;
  double stop_fitness = 2.0;
  std::uint32_t run = 0;  // the random stream's run counter (GeneticSearch)
};

/// A whole search, level after level, the population carried on the device from one level to the next.
struct GaRequest
{
  const std::vector<std::uint32_t>* gu = nullptr;  // the GA's packed configuration (kernel/sgp_ga.h)
  const std::vector<double>* gd = nullptr;
  std::vector<GaLevelRequest> levels;
  std::vector<Genome> seeds;  // the first level's first individuals (encoded in its space); random after
  /// The frame's budget (ga.max_frame_ms): asked before each generation on the host, which then stops with what it
  /// has (GaOutcome::cut). A device GA runs a request in one call and asks it only before (null: no budget).
  std::function<bool()> out_of_time;
};

struct GaLevelOutcome
{
  int generations = 0;               // generations run (the stop fitness ends a level early)
  std::vector<double> best_fitness;  // per generation, [0] the starting population's best
  std::vector<Genome> best_genome;   // the same individuals
};

struct GaOutcome
{
  std::vector<GaLevelOutcome> levels;
  std::vector<Genome> population;  // the last level's final population, best first
  std::vector<double> fitness;
  StereoCounts best_counts;
  bool cut = false;  // out_of_time stopped it before its generations were done
};

class FitnessBackend
{
 public:
  virtual ~FitnessBackend() = default;
  virtual std::string name() const = 0;
  /// Called when the model or the calibration changes.
  virtual void configure(const EvaluationSetup& setup) = 0;
  /// Called once per frame with that frame's label images (left, right).
  virtual void upload(const LabelImage& left, const LabelImage& right) = 0;
  /// Scores every pose; `counts` is resized to poses.size().
  virtual void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) = 0;

  /// Optional queries, answered by the backends that have something to say.
  /// Device backends: the last evaluate()'s transfer and kernel time; false where there is none.
  virtual bool deviceTiming(DeviceTiming* /*t*/) const { return false; }
  /// Why a backend switched to the CPU while running; empty while it runs as chosen.
  virtual std::string failure() const { return std::string(); }
  /// Whether it scores raw cameras (StereoRig::raw: each point through K and D); the device kernels project
  /// rectified cameras only, so the registry gives raw input to a backend that answers true.
  virtual bool projectsRawCameras() const { return false; }
  /// Device GAs (opencl_ga, hls_ga_csim, xrt_ga) run a whole request themselves and answer true; the
  /// outcome is bit-identical to the host GA's (GeneticSearch) for the same request. false: the caller runs
  /// the GA on the host, scoring through evaluate().
  virtual bool runGeneticSearch(const GaRequest& /*request*/, GaOutcome* /*outcome*/) { return false; }
  /// Host<->device transfers (each buffer write or read) since the backend was made; 0 for host backends.
  virtual long transfers() const { return 0; }
  /// What kind of device scores: "host" (the CPU backends and the C simulations), or the device's own word for
  /// itself: OpenCL's device type ("cpu", "gpu", "accelerator"), "fpga" for XRT.
  virtual std::string deviceKind() const { return "host"; }
};

}  // namespace stereo_ga_pose
