// OpenCL host for kernel/sgp_fitness.cl (OpenCL 1.2 C API): platform/device by option, program built from
// source with the build log in the error, label images uploaded once per frame, poses per call.
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "sgp_fitness.h"
#include "stereo_ga_pose/backends/device_backends.h"
#include "stereo_ga_pose/backends/device_buffers.h"
#include "stereo_ga_pose/core/data_paths.h"
#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace
{
std::string clError(cl_int e) { return "OpenCL error " + std::to_string(e); }

void check(cl_int e, const char* what)
{
  if (e != CL_SUCCESS)
  {
    throw BackendUnavailable(std::string("opencl: ") + what + " failed (" + clError(e) + ")");
  }
}

std::string readText(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
  {
    throw BackendUnavailable("opencl: kernel source '" + path + "' cannot be read (set opencl.kernel_dir)");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The kernel sources installed with the package (share/stereo_ga_pose/kernel), found at run time.
std::string installedKernelDir()
{
  try
  {
    return packageDataFile("kernel");
  }
  catch (const ConfigError& e)
  {
    throw BackendUnavailable(std::string("opencl: kernel sources not found: ") + e.what() +
                             " (or set opencl.kernel_dir)");
  }
}

cl_device_type deviceType(const std::string& t)
{
  if (t == "any")
  {
    return CL_DEVICE_TYPE_ALL;
  }
  if (t == "gpu")
  {
    return CL_DEVICE_TYPE_GPU;
  }
  if (t == "accelerator")
  {
    return CL_DEVICE_TYPE_ACCELERATOR;
  }
  if (t == "cpu")
  {
    return CL_DEVICE_TYPE_CPU;
  }
  if (t == "gpu_or_accelerator")
  {
    return CL_DEVICE_TYPE_GPU | CL_DEVICE_TYPE_ACCELERATOR;
  }
  throw BackendUnavailable("opencl: device_type '" + t + "' is not any, gpu, accelerator or cpu");
}

class OpenClBackend : public FitnessBackend
{
 public:
  explicit OpenClBackend(const OpenClOptions& o)
  {
    cl_uint np = 0;
    if (clGetPlatformIDs(0, nullptr, &np) != CL_SUCCESS || np == 0)
    {
      throw BackendUnavailable("opencl: no OpenCL platform (is an ICD such as pocl-opencl-icd installed?)");
    }
    std::vector<cl_platform_id> platforms(np);
    check(clGetPlatformIDs(np, platforms.data(), nullptr), "clGetPlatformIDs");
    const cl_device_type type = deviceType(o.device_type);
    for (cl_uint i = 0; i < np && !device_; ++i)
    {
      if (o.platform >= 0 && static_cast<cl_uint>(o.platform) != i)
      {
        continue;
      }
      cl_uint nd = 0;
      if (clGetDeviceIDs(platforms[i], type, 1, &device_, &nd) != CL_SUCCESS || nd == 0)
      {
        device_ = nullptr;
      }
    }
    if (!device_)
    {
      throw BackendUnavailable("opencl: no device of type '" + o.device_type + "'" +
                               (o.platform >= 0 ? " on platform " + std::to_string(o.platform) : std::string()));
    }
    char name[256] = {0};
    clGetDeviceInfo(device_, CL_DEVICE_NAME, sizeof(name) - 1, name, nullptr);
    device_name_ = name;
    cl_int e = CL_SUCCESS;
    ctx_ = clCreateContext(nullptr, 1, &device_, nullptr, nullptr, &e);
    check(e, "clCreateContext");
    queue_ = clCreateCommandQueue(ctx_, device_, CL_QUEUE_PROFILING_ENABLE, &e);
    check(e, "clCreateCommandQueue");
    const std::string dir = o.kernel_dir.empty() ? installedKernelDir() : o.kernel_dir;
    const std::string src = readText(dir + "/sgp_fitness.cl");
    const char* s = src.c_str();
    program_ = clCreateProgramWithSource(ctx_, 1, &s, nullptr, &e);
    check(e, "clCreateProgramWithSource");
    const std::string opts = "-I " + dir;
    if (clBuildProgram(program_, 1, &device_, opts.c_str(), nullptr, nullptr) != CL_SUCCESS)
    {
      std::size_t n = 0;
      clGetProgramBuildInfo(program_, device_, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
      std::string log(n, '\0');
      clGetProgramBuildInfo(program_, device_, CL_PROGRAM_BUILD_LOG, n, &log[0], nullptr);
      throw BackendUnavailable("opencl: building " + dir + "/sgp_fitness.cl for " + device_name_ +
                               " failed; build log:\n" + log);
    }
    kernel_ = clCreateKernel(program_, "sgp_fitness", &e);
    check(e, "clCreateKernel");
  }

  ~OpenClBackend() override
  {
    for (cl_mem m : {cfg_, labels_, poses_, counts_})
    {
      if (m)
      {
        clReleaseMemObject(m);
      }
    }
    if (kernel_)
    {
      clReleaseKernel(kernel_);
    }
    if (program_)
    {
      clReleaseProgram(program_);
    }
    if (queue_)
    {
      clReleaseCommandQueue(queue_);
    }
    if (ctx_)
    {
      clReleaseContext(ctx_);
    }
  }

  std::string name() const override { return "opencl"; }
  const std::string& deviceName() const { return device_name_; }

  void configure(const EvaluationSetup& setup) override
  {
    setup_ = setup;
    const std::vector<double> cfg = device_buffers::packConfig(setup);
    cfg_ = replace(cfg_, cfg.size() * sizeof(double), CL_MEM_READ_ONLY, "config buffer");
    check(clEnqueueWriteBuffer(queue_, cfg_, CL_TRUE, 0, cfg.size() * sizeof(double), cfg.data(), 0, nullptr, nullptr),
          "writing the config");
  }

  void upload(const LabelImage& left, const LabelImage& right) override
  {
    const std::vector<std::uint8_t> l = device_buffers::packLabels(setup_, left, right);
    if (l.size() != labels_size_)
    {
      labels_ = replace(labels_, l.size(), CL_MEM_READ_ONLY, "label buffer");
      labels_size_ = l.size();
    }
    check(clEnqueueWriteBuffer(queue_, labels_, CL_TRUE, 0, l.size(), l.data(), 0, nullptr, nullptr),
          "uploading the label images");
  }

  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override
  {
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t n = poses.size();
    if (n == 0)
    {
      counts.clear();
      return;
    }
    if (n > capacity_)
    {
      capacity_ = std::max<std::size_t>(n, 64);
      poses_ = replace(poses_, capacity_ * SGP_POSE_SIZE * sizeof(double), CL_MEM_READ_ONLY, "pose buffer");
      counts_ = replace(counts_, capacity_ * SGP_COUNTS_SIZE * sizeof(cl_int), CL_MEM_WRITE_ONLY, "count buffer");
    }
    device_buffers::packPoses(poses, host_poses_);
    host_counts_.resize(n * SGP_COUNTS_SIZE);
    const cl_int num = static_cast<cl_int>(n);
    check(clSetKernelArg(kernel_, 0, sizeof(cl_mem), &cfg_), "clSetKernelArg");
    check(clSetKernelArg(kernel_, 1, sizeof(cl_mem), &labels_), "clSetKernelArg");
    check(clSetKernelArg(kernel_, 2, sizeof(cl_mem), &poses_), "clSetKernelArg");
    check(clSetKernelArg(kernel_, 3, sizeof(cl_mem), &counts_), "clSetKernelArg");
    check(clSetKernelArg(kernel_, 4, sizeof(cl_int), &num), "clSetKernelArg");
    cl_event run = nullptr;
    check(clEnqueueWriteBuffer(queue_, poses_, CL_FALSE, 0, host_poses_.size() * sizeof(double), host_poses_.data(), 0,
                               nullptr, nullptr),
          "writing the poses");
    const std::size_t global = n;
    check(clEnqueueNDRangeKernel(queue_, kernel_, 1, nullptr, &global, nullptr, 0, nullptr, &run),
          "running the kernel");
    check(clEnqueueReadBuffer(queue_, counts_, CL_TRUE, 0, host_counts_.size() * sizeof(cl_int), host_counts_.data(), 0,
                              nullptr, nullptr),
          "reading the counts");
    cl_ulong start = 0, end = 0;
    clGetEventProfilingInfo(run, CL_PROFILING_COMMAND_START, sizeof(start), &start, nullptr);
    clGetEventProfilingInfo(run, CL_PROFILING_COMMAND_END, sizeof(end), &end, nullptr);
    clReleaseEvent(run);
    std::vector<std::int32_t> raw(host_counts_.begin(), host_counts_.end());
    device_buffers::unpackCounts(raw, setup_, counts);
    const double total = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    timing_.compute_ms = (end - start) * 1e-6;
    timing_.transfer_ms = std::max(0.0, total - timing_.compute_ms);
  }

  bool deviceTiming(DeviceTiming* t) const override
  {
    *t = timing_;
    return true;
  }

 private:
  DeviceTiming timing_;

  cl_mem replace(cl_mem old, std::size_t bytes, cl_mem_flags flags, const char* what)
  {
    if (old)
    {
      clReleaseMemObject(old);
    }
    cl_int e = CL_SUCCESS;
    cl_mem m = clCreateBuffer(ctx_, flags, bytes, nullptr, &e);
    check(e, what);
    return m;
  }

  cl_device_id device_ = nullptr;
  std::string device_name_;
  cl_context ctx_ = nullptr;
  cl_command_queue queue_ = nullptr;
  cl_program program_ = nullptr;
  cl_kernel kernel_ = nullptr;
  cl_mem cfg_ = nullptr, labels_ = nullptr, poses_ = nullptr, counts_ = nullptr;
  std::size_t labels_size_ = 0, capacity_ = 0;
  EvaluationSetup setup_;
  std::vector<double> host_poses_;
  std::vector<cl_int> host_counts_;
};
}  // namespace

std::unique_ptr<FitnessBackend> makeOpenClBackend(const OpenClOptions& o) { return std::make_unique<OpenClBackend>(o); }

}  // namespace stereo_ga_pose
