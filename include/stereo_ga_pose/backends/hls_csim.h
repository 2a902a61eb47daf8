// The FPGA kernel's C++ run on the host, as Vitis HLS C simulation runs it: the same packed buffers the XRT
// backend moves, handed to sgp_fitness() in process. The kernel's testbench and a reference for its speed.
#pragma once

#include <cstdint>
#include <vector>

#include "stereo_ga_pose/core/fitness_backend.h"

namespace stereo_ga_pose
{
class HlsCsimBackend : public FitnessBackend
{
 public:
  std::string name() const override { return "hls_csim"; }
  void configure(const EvaluationSetup& setup) override;
  void upload(const LabelImage& left, const LabelImage& right) override;
  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override;
  /// The transfers its XRT host (xrt) would make: the configuration, each upload, poses in and counts out.
  long transfers() const override { return transfers_; }

 protected:
  long transfers_ = 0;
  EvaluationSetup setup_;
  std::vector<double> config_, poses_;
  std::vector<std::uint8_t> labels_;
  std::vector<std::int32_t> counts_;
  bool labels_dirty_ = false;
};

/// The FPGA GA kernel's C++ (kernel/sgp_ga_hls.cpp) run on the host as C simulation: each search level in one
/// call of sgp_ga(), the population kept "on chip" between levels. Counts the transfers its XRT host makes
/// (xrt_ga): each level's labels once per frame, the space and seeds when they change, one result read.
class HlsGaCsimBackend : public HlsCsimBackend
{
 public:
  std::string name() const override { return "hls_ga_csim"; }
  void configure(const EvaluationSetup& setup) override;
  bool runGeneticSearch(const GaRequest& request, GaOutcome* outcome) override;

 private:
  std::vector<std::uint32_t> gu_;
  std::vector<double> gd_;
  std::vector<std::vector<double>> run_in_;
  std::vector<std::uint64_t> label_ids_;  // the label sets a board would hold in DDR (kept by id)
};

}  // namespace stereo_ga_pose
