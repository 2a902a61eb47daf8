// Factories of the device backends, each defined in its own library (stereo_ga_pose_backend_opencl,
// stereo_ga_pose_backend_xrt) and called only by the registry. Both throw BackendUnavailable naming the step
// that failed.
#pragma once

#include <memory>

#include "stereo_ga_pose/core/backend_options.h"
#include "stereo_ga_pose/core/fitness_backend.h"

namespace stereo_ga_pose
{
std::unique_ptr<FitnessBackend> makeOpenClBackend(const OpenClOptions& o);
/// The whole genetic search on the OpenCL device (kernel/sgp_ga.cl), bit-identical to the host GA.
std::unique_ptr<FitnessBackend> makeOpenClGaBackend(const OpenClOptions& o);
std::unique_ptr<FitnessBackend> makeXrtBackend(const XrtOptions& o);
/// The GA kernel (sgp_ga, kernel/sgp_ga_hls.cpp) through XRT: whole search levels on the FPGA.
std::unique_ptr<FitnessBackend> makeXrtGaBackend(const XrtOptions& o);
}  // namespace stereo_ga_pose
