#include "stereo_ga_pose/backends/device_backends.h"

#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/simd_level.h"

namespace stereo_ga_pose
{
bool openClTiming(const FitnessBackend& b, DeviceTiming* t);
bool xrtTiming(const FitnessBackend& b, DeviceTiming* t);

namespace
{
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
  const FitnessBackend& device() const { return *device_; }
  bool failed() const { return failed_; }
  const std::string& failure() const { return failure_; }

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
}  // namespace

bool deviceTiming(const FitnessBackend& b, DeviceTiming* t)
{
  if (const auto* f = dynamic_cast<const FallbackBackend*>(&b))
  {
    return !f->failed() && deviceTiming(f->device(), t);
  }
  return openClTiming(b, t) || xrtTiming(b, t);
}

std::string backendFailure(const FitnessBackend& b)
{
  const auto* f = dynamic_cast<const FallbackBackend*>(&b);
  return f && f->failed() ? f->failure() : std::string();
}

namespace
{
BackendChoice chooseBackend(const BackendOptions& o)
{
  BackendChoice c;
  const auto cpu = [&](const std::string& why)
  {
    c.backend = makeBackend("cpu", o.threads);
    c.reason = why;
    return std::move(c);
  };
  if (o.name == "opencl" || o.name == "xrt")
  {
    try
    {
      auto dev = o.name == "opencl" ? makeOpenClBackend(o.opencl) : makeXrtBackend(o.xrt);
      c.backend = std::make_unique<FallbackBackend>(std::move(dev), o.threads);
      c.reason = "backend " + o.name + " (as configured)";
      return c;
    }
    catch (const std::exception& e)
    {
      return cpu(std::string("backend cpu: ") + o.name + " is not usable, falling back to the CPU: " + e.what());
    }
  }
  if (o.name == "auto")
  {
    std::string why;
    if (!o.xrt.xclbin.empty())
    {
      try
      {
        c.backend = std::make_unique<FallbackBackend>(makeXrtBackend(o.xrt), o.threads);
        c.reason = "backend xrt (auto: device " + std::to_string(o.xrt.device) + " with " + o.xrt.xclbin + ")";
        return c;
      }
      catch (const std::exception& e)
      {
        why += std::string(e.what()) + "; ";
      }
    }
    else
    {
      why += "xrt: no xclbin given; ";
    }
    try
    {
      OpenClOptions ocl = o.opencl;
      ocl.device_type = "gpu_or_accelerator";  // never OpenCL on the CPU by surprise
      c.backend = std::make_unique<FallbackBackend>(makeOpenClBackend(ocl), o.threads);
      c.reason = "backend opencl (auto: a GPU or accelerator device; " + why + ")";
      return c;
    }
    catch (const std::exception& e)
    {
      why += e.what();
    }
    return cpu("backend cpu (auto: " + why + ")");
  }
  c.backend = makeBackend(o.name, o.threads);  // throws ConfigError for unknown names
  c.reason = "backend " + o.name + " (as configured)";
  return c;
}
}  // namespace

BackendChoice selectBackend(const BackendOptions& o)
{
  BackendChoice c = chooseBackend(o);
  // Classification (and the fast CPU fitness, the fallback of every device) runs SIMD kernels picked for
  // this CPU: say which, so a slow machine's log shows why.
  c.reason += "; CPU kernels: " + std::string(simdLevelName(cpuSimdLevel()));
  return c;
}

}  // namespace stereo_ga_pose
