#include "stereo_ga_pose/backends/registry.h"

#include <functional>

#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/hls_csim.h"
#include "stereo_ga_pose/backends/host_single_poses.h"
#include "stereo_ga_pose/core/cpu_reference.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/simd_level.h"
#if defined(SGP_HAVE_OPENCL) || defined(SGP_HAVE_XRT)
#include "stereo_ga_pose/backends/device_backends.h"
#endif

namespace stereo_ga_pose
{
namespace
{
using Factory = std::function<std::unique_ptr<FitnessBackend>(const BackendOptions&)>;

struct Entry
{
  BackendInfo info;
  Factory make;  // empty when this build lacks the backend
};

const std::vector<Entry>& entries()
{
  static const std::vector<Entry> e = {
      {{"cpu", true, false, "fast CPU path: SIMD kernels chosen at run time, thread pool"},
       [](const BackendOptions& o) { return std::make_unique<CpuFastBackend>(o.threads); }},
      {{"cpu_reference", true, false, "the plainly correct yardstick, one point at a time"},
       [](const BackendOptions&) { return std::make_unique<CpuReferenceBackend>(); }},
      {{"hls_csim", true, false, "the FPGA kernel's C++ run on the host (Vitis HLS C simulation)"},
       [](const BackendOptions&) { return std::make_unique<HlsCsimBackend>(); }},
      {{"hls_ga_csim", true, false,
        "the FPGA GA kernel's C++ (kernel/sgp_ga_hls.cpp) run on the host: whole search levels, C simulation"},
       [](const BackendOptions&) { return std::make_unique<HostScoresSinglePoses<HlsGaCsimBackend>>(); }},
#ifdef SGP_HAVE_OPENCL
      {{"opencl", true, true, "kernel/sgp_fitness.cl on an OpenCL device (falls back to cpu)"},
       [](const BackendOptions& o) { return makeOpenClBackend(o.opencl); }},
      {{"opencl_ga", true, true,
        "the whole GA on an OpenCL device, one enqueue per search level (kernel/sgp_ga.cl; falls back to cpu)"},
       [](const BackendOptions& o) { return makeOpenClGaBackend(o.opencl); }},
#else
      {{"opencl", false, true,
        "not built: configured with SGP_WITH_OPENCL=OFF or without OpenCL headers and ICD loader "
        "(apt-get install ocl-icd-opencl-dev opencl-headers)"},
       nullptr},
      {{"opencl_ga", false, true, "not built: configured without OpenCL, like opencl"}, nullptr},
#endif
#ifdef SGP_HAVE_XRT
      {{"xrt", true, true, "the FPGA kernel through XRT, needs an xclbin and a board (falls back to cpu)"},
       [](const BackendOptions& o) { return makeXrtBackend(o.xrt); }},
      {{"xrt_ga", true, true,
        "the whole GA on the FPGA through XRT (sgp_ga in the xclbin), needs a board (falls back to cpu)"},
       [](const BackendOptions& o) { return makeXrtGaBackend(o.xrt); }},
#else
      {{"xrt", false, true, "not built: configured with SGP_WITH_XRT=OFF or without XRT (apt-get install libxrt-dev)"},
       nullptr},
      {{"xrt_ga", false, true, "not built: configured without XRT, like xrt"}, nullptr},
#endif
  };
  return e;
}

const Entry* find(const std::string& name)
{
  for (const auto& e : entries())
  {
    if (e.info.name == name)
    {
      return &e;
    }
  }
  return nullptr;
}

std::string knownNames()
{
  std::string known;
  for (const auto& e : entries())
  {
    known += (known.empty() ? "" : ", ") + e.info.name + (e.make ? "" : " (not built)");
  }
  return known + ", auto";
}

// Runs a device backend and, the first time it throws, switches for good to the CPU backend. The CPU backend
// is configured and given the label images alongside the device (for the CPU backend that is a header copy),
// so it can take over in the middle of an estimate with the same counts.
class FallbackBackend : public FitnessBackend
{
 public:
  FallbackBackend(std::unique_ptr<FitnessBackend> device, int threads)
      : device_(std::move(device)), cpu_(std::make_unique<CpuFastBackend>(threads))
  {
  }
  std::string name() const override { return failed_ ? cpu_->name() : device_->name(); }
  void configure(const EvaluationSetup& setup) override
  {
    cpu_->configure(setup);
    guarded([&] { device_->configure(setup); });
  }
  void upload(const LabelImage& left, const LabelImage& right) override
  {
    cpu_->upload(left, right);
    guarded([&] { device_->upload(left, right); });
  }
  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override
  {
    if (!failed_ && guarded([&] { device_->evaluate(poses, counts); }))
    {
      return;
    }
    cpu_->evaluate(poses, counts);
  }
  bool runGeneticSearch(const GaRequest& request, GaOutcome* outcome) override
  {
    // A device GA that fails hands the request back: the host GA runs it, with the same outcome. The CPU
    // backend is given the last level's labels, as the device would have made them current.
    bool ran = false;
    if (!failed_ && guarded([&] { ran = device_->runGeneticSearch(request, outcome); }) && ran)
    {
      cpu_->upload(*request.levels.back().left, *request.levels.back().right);
      return true;
    }
    return false;
  }
  long transfers() const override { return device_->transfers(); }
  std::string deviceKind() const override { return failed_ ? cpu_->deviceKind() : device_->deviceKind(); }
  bool deviceTiming(DeviceTiming* t) const override { return !failed_ && device_->deviceTiming(t); }
  std::string failure() const override { return failed_ ? failure_ : std::string(); }

 private:
  template <typename F>
  bool guarded(F f)
  {
    if (failed_)
    {
      return false;
    }
    try
    {
      f();
      return true;
    }
    catch (const std::exception& e)
    {
      failed_ = true;
      failure_ = e.what();
      return false;
    }
  }
  std::unique_ptr<FitnessBackend> device_, cpu_;
  bool failed_ = false;
  std::string failure_;
};

BackendChoice chooseBackend(const BackendOptions& o)
{
  BackendChoice c;
  const auto cpu = [&](const std::string& why)
  {
    BackendOptions co = o;
    co.name = "cpu";
    c.backend = makeBackend(co);
    c.reason = why;
    return std::move(c);
  };
  const auto device = [&](const std::string& name, BackendOptions d)
  {
    d.name = name;
    return std::make_unique<FallbackBackend>(makeBackend(d), o.threads);
  };
  if (o.name == "auto")
  {
    std::string why;
    if (!find("xrt")->make)
    {
      why += "xrt: not built; ";
    }
    else if (o.xrt.xclbin.empty())
    {
      why += "xrt: no xclbin given; ";
    }
    else
    {
      try
      {
        c.backend = device("xrt", o);
        c.reason = "backend xrt (auto: device " + std::to_string(o.xrt.device) + " with " + o.xrt.xclbin + ")";
        return c;
      }
      catch (const std::exception& e)
      {
        why += std::string(e.what()) + "; ";
      }
    }
    if (!find("opencl")->make)
    {
      why += "opencl: not built";
    }
    else
    {
      try
      {
        BackendOptions d = o;
        d.opencl.device_type = "gpu_or_accelerator";  // never OpenCL on the CPU by surprise
        c.backend = device("opencl", d);
        c.reason = "backend opencl (auto: a GPU or accelerator device; " + why + ")";
        return c;
      }
      catch (const std::exception& e)
      {
        why += e.what();
      }
    }
    return cpu("backend cpu (auto: " + why + ")");
  }
  const Entry* e = find(o.name);
  if (e && e->make && e->info.device)
  {
    try
    {
      c.backend = device(o.name, o);
      c.reason = "backend " + o.name + " (as configured)";
      return c;
    }
    catch (const BackendUnavailable& ex)
    {
      return cpu("backend cpu: " + o.name + " is not usable, falling back to the CPU: " + ex.what());
    }
  }
  if (e && !e->make)
  {
    return cpu("backend cpu: " + o.name + " is " + e->info.description);
  }
  c.backend = makeBackend(o);  // throws ConfigError for unknown names
  c.reason = "backend " + o.name + " (as configured)";
  return c;
}
}  // namespace

std::vector<BackendInfo> listBackends()
{
  std::vector<BackendInfo> out;
  for (const auto& e : entries())
  {
    out.push_back(e.info);
  }
  return out;
}

std::vector<std::string> hostBackends()
{
  std::vector<std::string> out;
  for (const auto& e : entries())
  {
    if (e.make && !e.info.device)
    {
      out.push_back(e.info.name);
    }
  }
  return out;
}

std::unique_ptr<FitnessBackend> makeBackend(const BackendOptions& o)
{
  const Entry* e = find(o.name);
  if (!e)
  {
    throw ConfigError("backend '" + o.name + "' is not known; available: " + knownNames());
  }
  if (!e->make)
  {
    throw ConfigError("backend '" + o.name + "' is " + e->info.description);
  }
  return e->make(o);
}

BackendChoice selectBackend(const BackendOptions& o)
{
  BackendChoice c = chooseBackend(o);
  // Classification (and the fast CPU fitness, the fallback of every device) runs SIMD kernels picked for
  // this CPU: say which, so a slow machine's log shows why.
  c.reason += "; CPU kernels: " + std::string(simdLevelName(cpuSimdLevel()));
  return c;
}

std::unique_ptr<PoseEstimator> makePoseEstimator(const ObjectModel& model, const StereoRig& rig,
                                                 const EstimatorParams& params)
{
  params.validate(params.source);
  BackendChoice choice;
  try
  {
    choice = selectBackend(params.backendOptions());
  }
  catch (const ConfigError& e)
  {
    throw ConfigError(params.source + ": " + e.what());  // e.g. an unknown backend: name the file that says it
  }
  if (rig.isRaw() && !choice.backend->projectsRawCameras())
  {
    // The device kernels (and their host C simulation) project rectified cameras only: say so once, up front,
    // rather than as a failure in the middle of the first frame.
    const std::string asked = choice.backend->name();
    BackendOptions cpu = params.backendOptions();
    cpu.name = "cpu";
    choice = selectBackend(cpu);
    choice.reason = "backend cpu: " + asked +
                    " was asked for, but raw input (each camera through its K and D) is not in the device kernels "
                    "yet; " +
                    choice.reason;
  }
  return std::make_unique<PoseEstimator>(model, rig, params, std::move(choice.backend), choice.reason);
}

}  // namespace stereo_ga_pose
