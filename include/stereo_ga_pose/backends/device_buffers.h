// Host side of the device kernels' buffers (layout in kernel/sgp_fitness.h): packs the setup, label images
// and poses, unpacks the counts. One piece of code for the XRT and OpenCL hosts and the kernel's C-sim
// testbench, so the data path tested in process is the one the devices get.
#pragma once

#include <cstdint>
#include <vector>

#include "stereo_ga_pose/core/evaluation.h"

namespace stereo_ga_pose
{
namespace device_buffers
{
/// Throws ConfigError when the model or images exceed the kernel's static sizes (SGP_MAX_*).
std::vector<double> packConfig(const EvaluationSetup& setup);
/// Left then right label image, row-major; each must have its camera's size.
std::vector<std::uint8_t> packLabels(const EvaluationSetup& setup, const LabelImage& left, const LabelImage& right);
/// Rotation matrices are computed exactly as the CPU paths compute them (normalized().toRotationMatrix()).
void packPoses(const std::vector<Pose>& poses, std::vector<double>& out);
void unpackCounts(const std::vector<std::int32_t>& raw, const EvaluationSetup& setup, std::vector<StereoCounts>& out);
int maxPopulation();
}  // namespace device_buffers
}  // namespace stereo_ga_pose
