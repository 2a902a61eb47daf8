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

 private:
  EvaluationSetup setup_;
  std::vector<double> config_, poses_;
  std::vector<std::uint8_t> labels_;
  std::vector<std::int32_t> counts_;
  bool labels_dirty_ = false;
};

}  // namespace stereo_ga_pose
