// OpenCL host for kernel/sgp_fitness.cl (OpenCL 1.2 C API): platform/device by option, program built from
// source with the build log in the error, label images uploaded once per frame, poses per call.
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>

#include "sgp_fitness.h"
#include "sgp_ga.h"
#include "stereo_ga_pose/backends/device_backends.h"
#include "stereo_ga_pose/backends/device_buffers.h"
#include "stereo_ga_pose/backends/host_single_poses.h"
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
  /// `program`: the kernel source file (sgp_fitness.cl; sgp_ga.cl holds the GA kernel and includes it).
  explicit OpenClBackend(const OpenClOptions& o, const std::string& program = "sgp_fitness.cl")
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
    cl_device_type found = 0;
    clGetDeviceInfo(device_, CL_DEVICE_TYPE, sizeof(found), &found, nullptr);
    device_kind_ = (found & CL_DEVICE_TYPE_GPU)           ? "gpu"
                   : (found & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                   : (found & CL_DEVICE_TYPE_CPU)         ? "cpu"
                                                          : "other";
    cl_int e = CL_SUCCESS;
    ctx_ = clCreateContext(nullptr, 1, &device_, nullptr, nullptr, &e);
    check(e, "clCreateContext");
    queue_ = clCreateCommandQueue(ctx_, device_, CL_QUEUE_PROFILING_ENABLE, &e);
    check(e, "clCreateCommandQueue");
    const std::string dir = o.kernel_dir.empty() ? installedKernelDir() : o.kernel_dir;
    const std::string src = readText(dir + "/" + program);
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
      throw BackendUnavailable("opencl: building " + dir + "/" + program + " for " + device_name_ +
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
  std::string deviceKind() const override { return device_kind_; }

  void configure(const EvaluationSetup& setup) override
  {
    setup_ = setup;
    const std::vector<double> cfg = device_buffers::packConfig(setup);
    cfg_ = replace(cfg_, cfg.size() * sizeof(double), CL_MEM_READ_ONLY, "config buffer");
    check(clEnqueueWriteBuffer(queue_, cfg_, CL_TRUE, 0, cfg.size() * sizeof(double), cfg.data(), 0, nullptr, nullptr),
          "writing the config");
    ++transfers_;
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
    ++transfers_;
    current_labels_ = labels_;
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
    check(clSetKernelArg(kernel_, 1, sizeof(cl_mem), &current_labels_), "clSetKernelArg");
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
    transfers_ += 2;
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
  long transfers() const override { return transfers_; }

 protected:
  DeviceTiming timing_;
  long transfers_ = 0;
  cl_mem current_labels_ = nullptr;  // what evaluate() scores on: labels_, or a GA level's cached labels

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
  std::string device_kind_;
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

// The whole genetic search on the device (kernel/sgp_ga.cl): one enqueue per level, the population kept in
// device memory from level to level, the labels of each level uploaded once per frame (kept by their id),
// and one read per request. Single poses (the refinement's check) are scored on the host
// (HostScoresSinglePoses), which gives the same counts without a round trip.
class OpenClGaBackend : public OpenClBackend
{
 public:
  explicit OpenClGaBackend(const OpenClOptions& o) : OpenClBackend(o, "sgp_ga.cl")
  {
    cl_int e = CL_SUCCESS;
    ga_kernel_ = clCreateKernel(program_, "sgp_ga_level", &e);
    check(e, "clCreateKernel(sgp_ga_level)");
    check(clGetKernelWorkGroupInfo(ga_kernel_, device_, CL_KERNEL_WORK_GROUP_SIZE, sizeof(max_group_), &max_group_,
                                   nullptr),
          "clGetKernelWorkGroupInfo");
    check(clGetDeviceInfo(device_, CL_DEVICE_LOCAL_MEM_SIZE, sizeof(local_mem_), &local_mem_, nullptr),
          "clGetDeviceInfo(CL_DEVICE_LOCAL_MEM_SIZE)");
  }
  ~OpenClGaBackend() override
  {
    for (auto& c : cache_)
    {
      clReleaseMemObject(c.mem);
    }
    for (cl_mem m : {gu_mem_, gd_mem_, pop_mem_, fit_mem_, cnt_mem_, out_mem_})
    {
      if (m)
      {
        clReleaseMemObject(m);
      }
    }
    for (cl_mem m : run_in_mem_)
    {
      clReleaseMemObject(m);
    }
    if (ga_kernel_)
    {
      clReleaseKernel(ga_kernel_);
    }
  }

  std::string name() const override { return "opencl_ga"; }

  void configure(const EvaluationSetup& setup) override
  {
    OpenClBackend::configure(setup);
    for (auto& c : cache_)
    {
      clReleaseMemObject(c.mem);
    }
    cache_.clear();
  }

  bool runGeneticSearch(const GaRequest& req, GaOutcome* out) override
  {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<std::uint32_t>& gu = *req.gu;
    const int n = static_cast<int>(gu[SGP_GU_POPULATION]);
    int n2 = 1;
    while (n2 < n)
    {
      n2 <<= 1;
    }
    // What the kernel cannot take runs on the host, with the same outcome.
    if (n > SGP_MAX_POPULATION || gu[SGP_GU_NUM_ANCHORS] > SGP_GA_MAX_ANCHORS ||
        static_cast<cl_ulong>(n2) * (sizeof(cl_double) + sizeof(cl_uint)) > local_mem_ / 2)
    {
      return false;
    }
    writeIfChanged(gu_mem_, gu_host_, std::vector<std::uint32_t>(gu.begin(), gu.end()), "the GA configuration");
    std::vector<double> gd(SGP_GD_SIZE, 0.0);
    std::copy(req.gd->begin(), req.gd->end(), gd.begin());
    writeIfChanged(gd_mem_, gd_host_, gd, "the GA anchors");
    if (n != population_)
    {
      population_ = n;
      pop_mem_ = replace(pop_mem_, 2 * 6 * n * sizeof(cl_uint), CL_MEM_READ_WRITE, "population buffer");
      fit_mem_ = replace(fit_mem_, 2 * n * sizeof(cl_double), CL_MEM_READ_WRITE, "fitness buffer");
      cnt_mem_ = replace(cnt_mem_, 2 * 4 * n * sizeof(cl_int), CL_MEM_READ_WRITE, "count buffer");
    }
    std::vector<int> level_out;
    int final_out = 0;
    const int size = device_buffers::gaOutputLayout(req, n, &level_out, &final_out);
    if (static_cast<std::size_t>(size) > out_size_)
    {
      out_size_ = static_cast<std::size_t>(size);
      out_mem_ = replace(out_mem_, out_size_ * sizeof(cl_double), CL_MEM_READ_WRITE, "result buffer");
    }
    run_in_mem_.resize(std::max(run_in_mem_.size(), req.levels.size()), nullptr);
    run_in_host_.resize(run_in_mem_.size());
    const std::size_t group = std::min<std::size_t>({static_cast<std::size_t>(n2), max_group_, kMaxGroup});
    const int points = setup_.pointsPerCamera();
    for (std::size_t l = 0; l < req.levels.size(); ++l)
    {
      const GaLevelRequest& lv = req.levels[l];
      int num_seeds = 0;
      const std::vector<double> in = device_buffers::gaRunInput(req, l, n, &num_seeds);
      writeIfChanged(run_in_mem_[l], run_in_host_[l], in, "the search space and seeds");
      cl_mem labels = labelsFor(lv);
      const cl_int carry = l > 0 ? 1 : 0;
      const cl_uint run = lv.run;
      const cl_int generations = lv.generations, lo = level_out[l], fo = final_out, nn2 = n2;
      const cl_double stop = lv.stop_fitness;
      int a = 0;
      const auto arg = [&](std::size_t bytes, const void* v)
      { check(clSetKernelArg(ga_kernel_, a++, bytes, v), "clSetKernelArg"); };
      arg(sizeof(cl_mem), &cfg_);
      arg(sizeof(cl_mem), &labels);
      arg(sizeof(cl_mem), &gu_mem_);
      arg(sizeof(cl_mem), &gd_mem_);
      arg(sizeof(cl_mem), &run_in_mem_[l]);
      arg(sizeof(cl_int), &num_seeds);
      arg(sizeof(cl_int), &carry);
      arg(sizeof(cl_uint), &run);
      arg(sizeof(cl_int), &generations);
      arg(sizeof(cl_double), &stop);
      arg(sizeof(cl_int), &points);
      arg(sizeof(cl_mem), &pop_mem_);
      arg(sizeof(cl_mem), &fit_mem_);
      arg(sizeof(cl_mem), &cnt_mem_);
      arg(sizeof(cl_mem), &out_mem_);
      arg(sizeof(cl_int), &lo);
      arg(sizeof(cl_int), &fo);
      arg(sizeof(cl_int), &nn2);
      arg(n2 * sizeof(cl_double), nullptr);
      arg(n2 * sizeof(cl_uint), nullptr);
      check(clEnqueueNDRangeKernel(queue_, ga_kernel_, 1, nullptr, &group, &group, 0, nullptr, nullptr),
            "running the GA kernel");
    }
    std::vector<double> res(static_cast<std::size_t>(size));
    check(
        clEnqueueReadBuffer(queue_, out_mem_, CL_TRUE, 0, res.size() * sizeof(double), res.data(), 0, nullptr, nullptr),
        "reading the GA result");
    ++transfers_;
    device_buffers::unpackGaOutcome(req, res, level_out, final_out, n, setup_, out);
    current_labels_ = labelsFor(req.levels.back());  // the last level's labels are now the current ones
    timing_.compute_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    timing_.transfer_ms = 0.0;
    return true;
  }

 private:
  static constexpr std::size_t kMaxGroup = 256;
  static constexpr std::size_t kCachedLabels = 6;

  struct CachedLabels
  {
    std::uint64_t id = 0;
    cl_mem mem = nullptr;
    std::vector<std::uint8_t> host;  // kept alive: the write does not block
    std::uint64_t used = 0;
  };

  template <typename T>
  void writeIfChanged(cl_mem& mem, std::vector<T>& host, const std::vector<T>& now, const char* what)
  {
    if (mem && host == now)
    {
      return;
    }
    if (!mem || host.size() != now.size())
    {
      mem = replace(mem, std::max<std::size_t>(1, now.size()) * sizeof(T), CL_MEM_READ_ONLY, what);
    }
    host = now;
    check(clEnqueueWriteBuffer(queue_, mem, CL_FALSE, 0, host.size() * sizeof(T), host.data(), 0, nullptr, nullptr),
          what);
    ++transfers_;
  }

  // The device buffer of a level's labels: uploaded the first time its id is seen (ids change every frame).
  cl_mem labelsFor(const GaLevelRequest& lv)
  {
    ++clock_;
    for (auto& c : cache_)
    {
      if (lv.labels_id != 0 && c.id == lv.labels_id)
      {
        c.used = clock_;
        return c.mem;
      }
    }
    CachedLabels* slot = nullptr;
    if (cache_.size() < kCachedLabels)
    {
      cache_.emplace_back();
      slot = &cache_.back();
    }
    else
    {
      slot = &*std::min_element(cache_.begin(), cache_.end(),
                                [](const CachedLabels& a, const CachedLabels& b) { return a.used < b.used; });
    }
    slot->host = device_buffers::packLabels(setup_, *lv.left, *lv.right);
    if (!slot->mem)
    {
      slot->mem = replace(nullptr, 2 * SGP_MAX_WIDTH * SGP_MAX_HEIGHT, CL_MEM_READ_ONLY, "label cache buffer");
    }
    check(
        clEnqueueWriteBuffer(queue_, slot->mem, CL_FALSE, 0, slot->host.size(), slot->host.data(), 0, nullptr, nullptr),
        "uploading a level's label images");
    ++transfers_;
    slot->id = lv.labels_id;
    slot->used = clock_;
    return slot->mem;
  }

  cl_kernel ga_kernel_ = nullptr;
  std::size_t max_group_ = 1;
  cl_ulong local_mem_ = 0;
  cl_mem gu_mem_ = nullptr, gd_mem_ = nullptr, pop_mem_ = nullptr, fit_mem_ = nullptr, cnt_mem_ = nullptr,
         out_mem_ = nullptr;
  std::vector<std::uint32_t> gu_host_;
  std::vector<double> gd_host_;
  std::vector<cl_mem> run_in_mem_;
  std::vector<std::vector<double>> run_in_host_;
  std::vector<CachedLabels> cache_;
  std::uint64_t clock_ = 0;
  int population_ = 0;
  std::size_t out_size_ = 0;
};
}  // namespace

std::unique_ptr<FitnessBackend> makeOpenClBackend(const OpenClOptions& o) { return std::make_unique<OpenClBackend>(o); }
std::unique_ptr<FitnessBackend> makeOpenClGaBackend(const OpenClOptions& o)
{
  return std::make_unique<HostScoresSinglePoses<OpenClGaBackend>>(o);
}

}  // namespace stereo_ga_pose
