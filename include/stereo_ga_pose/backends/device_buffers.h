// Host side of the device kernels' buffers (layout in kernel/sgp_fitness.h): packs the setup, label images
// and poses, unpacks the counts. One piece of code for the XRT and OpenCL hosts and the kernel's C-sim
// testbench, so the data path tested in process is the one the devices get.
#pragma once

#include <cstdint>
#include <vector>

#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/fitness_backend.h"

namespace stereo_ga_pose
{
namespace device_buffers
{
/// Throws ConfigError when the model or images exceed the kernel's static sizes (SGP_MAX_*).
std::vector<double> packConfig(const EvaluationSetup& setup);
/// Left then right label image, row-major; each must have its camera's size.
std::vector<std::uint8_t> packLabels(const EvaluationSetup& setup, const LabelImage& left, const LabelImage& right);
/// Rotation matrices are computed exactly as the CPU paths compute them (Pose::rotationMatrix()).
void packPoses(const std::vector<Pose>& poses, std::vector<double>& out);
void unpackCounts(const std::vector<std::int32_t>& raw, const EvaluationSetup& setup, std::vector<StereoCounts>& out);
int maxPopulation();

/// Where a device GA writes each level's result and the final population (kernel/sgp_ga.h); returns the size.
int gaOutputLayout(const GaRequest& request, int population, std::vector<int>* level_out, int* final_out);
/// What a device GA sends in per level: the space, then (first level) the seeds' genes.
std::vector<double> gaRunInput(const GaRequest& request, std::size_t level, int population, int* num_seeds);
/// The outcome from a device GA's result area.
void unpackGaOutcome(const GaRequest& request, const std::vector<double>& result, const std::vector<int>& level_out,
                     int final_out, int population, const EvaluationSetup& setup, GaOutcome* out);
}  // namespace device_buffers
}  // namespace stereo_ga_pose
