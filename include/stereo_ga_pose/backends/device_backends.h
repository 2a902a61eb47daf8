// Device fitness backends (OpenCL, XRT), the CPU fallback wrapper, and the selection of a backend by name
// with the reason for the choice. Device failures are normal (no board, no driver): they become a specific
// message and the CPU backend, never a crash.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "stereo_ga_pose/core/fitness_backend.h"

namespace stereo_ga_pose
{
/// A device backend that cannot start or run; the message says which step failed and why.
class BackendUnavailable : public std::runtime_error
{
 public:
  explicit BackendUnavailable(const std::string& what) : std::runtime_error(what) {}
};

struct OpenClOptions
{
  int platform = -1;                // -1: the first platform with a matching device
  std::string device_type = "any";  // any | gpu | accelerator | cpu
  std::string kernel_dir;           // folder of sgp_fitness.cl and sgp_fitness.h; empty: the package's kernel/
};

struct XrtOptions
{
  int device = 0;
  std::string xclbin;  // path of the xclbin built by kernel/Makefile
  std::string kernel = "sgp_fitness";
  int timeout_ms = 1000;
};

struct BackendOptions
{
  std::string name = "cpu";  // cpu | cpu_reference | hls_csim | opencl | xrt | auto
  int threads = 0;
  OpenClOptions opencl;
  XrtOptions xrt;
};

/// Timing of the last evaluate() of a device backend, for the bench.
struct DeviceTiming
{
  double transfer_ms = 0.0;  // poses in, counts out
  double compute_ms = 0.0;   // kernel
};

std::unique_ptr<FitnessBackend> makeOpenClBackend(const OpenClOptions& o);  // throws BackendUnavailable
std::unique_ptr<FitnessBackend> makeXrtBackend(const XrtOptions& o);        // throws BackendUnavailable
/// Last timing of an OpenCL or XRT backend; false for other backends.
bool deviceTiming(const FitnessBackend& b, DeviceTiming* t);

/// Why a device backend switched to the CPU while running; empty while it runs (or for CPU backends).
std::string backendFailure(const FitnessBackend& b);

struct BackendChoice
{
  std::unique_ptr<FitnessBackend> backend;
  std::string reason;  // one line: what was chosen and why (logged once by the shells)
};

/// `opencl` and `xrt` fall back to the CPU backend when the device cannot start; `auto` tries XRT (when an
/// xclbin is given), then an OpenCL GPU or accelerator (never OpenCL on the CPU), then the CPU. Whatever
/// device is chosen is wrapped so that a failure while running switches to the CPU backend too.
/// Throws ConfigError for an unknown name.
BackendChoice selectBackend(const BackendOptions& o);

}  // namespace stereo_ga_pose
