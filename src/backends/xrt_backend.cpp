// XRT host for the FPGA kernel (kernel/sgp_fitness_hls.cpp built by kernel/Makefile): xrt::device,
// load_xclbin, xrt::kernel, xrt::bo with sync, xrt::run with a timeout. Every failure becomes a
// BackendUnavailable naming the step, which the selection turns into the CPU fallback.
#include <xrt/xrt_bo.h>
#include <xrt/xrt_device.h>
#include <xrt/xrt_kernel.h>

#include <chrono>
#include <cstdlib>
#include <fstream>

#include "sgp_fitness.h"
#include "stereo_ga_pose/backends/device_backends.h"
#include "stereo_ga_pose/backends/device_buffers.h"
#include "stereo_ga_pose/core/data_paths.h"
#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace
{
class XrtBackend : public FitnessBackend
{
 public:
  explicit XrtBackend(const XrtOptions& o) : opt_(o)
  {
    if (o.xclbin.empty())
    {
      throw BackendUnavailable("xrt: no xclbin given (xrt.xclbin); build one with kernel/Makefile (needs Vitis)");
    }
    if (!std::ifstream(o.xclbin).good())
    {
      throw BackendUnavailable("xrt: xclbin '" + o.xclbin + "' cannot be read");
    }
    const char* emu = std::getenv("XCL_EMULATION_MODE");
    if (!std::getenv("XILINX_XRT") && !emu)
    {
      throw BackendUnavailable("xrt: XILINX_XRT is not set (source the XRT setup.sh of the board's runtime)");
    }
    try
    {
      device_ = xrt::device(static_cast<unsigned int>(o.device));
    }
    catch (const std::exception& e)
    {
      throw BackendUnavailable("xrt: cannot open device " + std::to_string(o.device) + ": " + e.what());
    }
    try
    {
      const xrt::uuid uuid = device_.load_xclbin(o.xclbin);
      kernel_ = xrt::kernel(device_, uuid, o.kernel);
    }
    catch (const std::exception& e)
    {
      throw BackendUnavailable("xrt: cannot load kernel '" + o.kernel + "' from '" + o.xclbin + "': " + e.what());
    }
    try
    {
      cfg_ = xrt::bo(device_, SGP_CFG_SIZE * sizeof(double), kernel_.group_id(0));
      labels_ = xrt::bo(device_, 2 * SGP_MAX_WIDTH * SGP_MAX_HEIGHT, kernel_.group_id(1));
      poses_ = xrt::bo(device_, SGP_MAX_POPULATION * SGP_POSE_SIZE * sizeof(double), kernel_.group_id(2));
      counts_ = xrt::bo(device_, SGP_MAX_POPULATION * SGP_COUNTS_SIZE * sizeof(int), kernel_.group_id(3));
    }
    catch (const std::exception& e)
    {
      throw BackendUnavailable(std::string("xrt: cannot allocate device buffers: ") + e.what());
    }
  }

  std::string name() const override { return "xrt"; }

  void configure(const EvaluationSetup& setup) override
  {
    setup_ = setup;
    const std::vector<double> c = device_buffers::packConfig(setup);
    cfg_.write(c.data(), c.size() * sizeof(double), 0);
    cfg_.sync(XCL_BO_SYNC_BO_TO_DEVICE);
  }

  void upload(const LabelImage& left, const LabelImage& right) override
  {
    const std::vector<std::uint8_t> l = device_buffers::packLabels(setup_, left, right);
    labels_.write(l.data(), l.size(), 0);
    labels_.sync(XCL_BO_SYNC_BO_TO_DEVICE, l.size(), 0);
    load_labels_ = 1;  // the next run copies them into on-chip memory
  }

  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override
  {
    counts.clear();
    timing_ = DeviceTiming();
    const std::size_t chunk = SGP_MAX_POPULATION;
    for (std::size_t b = 0; b < poses.size(); b += chunk)
    {
      const std::vector<Pose> part(poses.begin() + b, poses.begin() + std::min(poses.size(), b + chunk));
      const auto t0 = std::chrono::steady_clock::now();
      device_buffers::packPoses(part, host_poses_);
      poses_.write(host_poses_.data(), host_poses_.size() * sizeof(double), 0);
      poses_.sync(XCL_BO_SYNC_BO_TO_DEVICE, host_poses_.size() * sizeof(double), 0);
      const auto t1 = std::chrono::steady_clock::now();
      xrt::run run = kernel_(cfg_, labels_, poses_, counts_, static_cast<int>(part.size()), load_labels_);
      const auto state = run.wait(std::chrono::milliseconds(opt_.timeout_ms));
      if (state != ERT_CMD_STATE_COMPLETED)
      {
        throw BackendUnavailable("xrt: kernel run did not complete within " + std::to_string(opt_.timeout_ms) +
                                 " ms (state " + std::to_string(static_cast<int>(state)) + ")");
      }
      load_labels_ = 0;
      const auto t2 = std::chrono::steady_clock::now();
      raw_.resize(part.size() * SGP_COUNTS_SIZE);
      counts_.sync(XCL_BO_SYNC_BO_FROM_DEVICE, raw_.size() * sizeof(int), 0);
      counts_.read(raw_.data(), raw_.size() * sizeof(int), 0);
      const auto t3 = std::chrono::steady_clock::now();
      std::vector<StereoCounts> c;
      device_buffers::unpackCounts(raw_, setup_, c);
      counts.insert(counts.end(), c.begin(), c.end());
      using ms = std::chrono::duration<double, std::milli>;
      timing_.transfer_ms += ms(t1 - t0).count() + ms(t3 - t2).count();
      timing_.compute_ms += ms(t2 - t1).count();
    }
  }

  bool deviceTiming(DeviceTiming* t) const override
  {
    *t = timing_;
    return true;
  }

 private:
  DeviceTiming timing_;

  XrtOptions opt_;
  xrt::device device_;
  xrt::kernel kernel_;
  xrt::bo cfg_, labels_, poses_, counts_;
  EvaluationSetup setup_;
  std::vector<double> host_poses_;
  std::vector<std::int32_t> raw_;
  int load_labels_ = 1;
};
}  // namespace

std::unique_ptr<FitnessBackend> makeXrtBackend(const XrtOptions& o) { return std::make_unique<XrtBackend>(o); }

}  // namespace stereo_ga_pose
