// XRT host for the FPGA kernel (kernel/sgp_fitness_hls.cpp built by kernel/Makefile): xrt::device,
// load_xclbin, xrt::kernel, xrt::bo with sync, xrt::run with a timeout. Every failure becomes a
// BackendUnavailable naming the step, which the selection turns into the CPU fallback.
#include <xrt/xrt_bo.h>
#include <xrt/xrt_device.h>
#include <xrt/xrt_kernel.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>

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
class XrtBackend : public FitnessBackend
{
 public:
  explicit XrtBackend(const XrtOptions& o, const char* name = "xrt") : opt_(o), name_(name)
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
      uuid_ = device_.load_xclbin(o.xclbin);
      kernel_ = xrt::kernel(device_, uuid_, o.kernel);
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

  std::string name() const override { return name_; }
  std::string deviceKind() const override { return "fpga"; }

  void configure(const EvaluationSetup& setup) override
  {
    setup_ = setup;
    const std::vector<double> c = device_buffers::packConfig(setup);
    cfg_.write(c.data(), c.size() * sizeof(double), 0);
    cfg_.sync(XCL_BO_SYNC_BO_TO_DEVICE);
    ++transfers_;
  }

  void upload(const LabelImage& left, const LabelImage& right) override
  {
    const std::vector<std::uint8_t> l = device_buffers::packLabels(setup_, left, right);
    labels_.write(l.data(), l.size(), 0);
    labels_.sync(XCL_BO_SYNC_BO_TO_DEVICE, l.size(), 0);
    load_labels_ = 1;  // the next run copies them into on-chip memory
    pending_labels_.clear();
    ++transfers_;
  }

  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override
  {
    if (!pending_labels_.empty())
    {
      // A GA request left its last level's labels for the fitness kernel: they go in with this first run.
      labels_.write(pending_labels_.data(), pending_labels_.size(), 0);
      labels_.sync(XCL_BO_SYNC_BO_TO_DEVICE, pending_labels_.size(), 0);
      load_labels_ = 1;
      ++transfers_;
      pending_labels_.clear();
    }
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
      transfers_ += 2;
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
  long transfers() const override { return transfers_; }

 protected:
  DeviceTiming timing_;
  long transfers_ = 0;

  XrtOptions opt_;
  std::string name_;
  xrt::uuid uuid_;
  xrt::device device_;
  xrt::kernel kernel_;
  xrt::bo cfg_, labels_, poses_, counts_;
  EvaluationSetup setup_;
  std::vector<double> host_poses_;
  std::vector<std::int32_t> raw_;
  int load_labels_ = 1;
  std::vector<std::uint8_t> pending_labels_;
};

// The GA kernel (kernel/sgp_ga_hls.cpp, in the same xclbin as sgp_fitness) driven like the fitness kernel: one
// run per search level, the population kept in BRAM between levels; per frame each level's labels go into
// their own DDR buffer once, the space and seeds when they change, and one result read comes back.
class XrtGaBackend : public XrtBackend
{
 public:
  explicit XrtGaBackend(const XrtOptions& o) : XrtBackend(o, "xrt_ga")
  {
    try
    {
      ga_ = xrt::kernel(device_, uuid_, "sgp_ga");
    }
    catch (const std::exception& e)
    {
      throw BackendUnavailable("xrt_ga: the xclbin '" + o.xclbin +
                               "' has no kernel 'sgp_ga' (build it with kernel/Makefile's all target): " + e.what());
    }
    try
    {
      gu_ = xrt::bo(device_, SGP_GU_SIZE * sizeof(sgp_u32), ga_.group_id(2));
      gd_ = xrt::bo(device_, SGP_GD_SIZE * sizeof(double), ga_.group_id(3));
      out_ = xrt::bo(device_, 65536 * sizeof(double), ga_.group_id(11));
    }
    catch (const std::exception& e)
    {
      throw BackendUnavailable(std::string("xrt_ga: cannot allocate device buffers: ") + e.what());
    }
  }

  bool runGeneticSearch(const GaRequest& req, GaOutcome* out) override
  {
    const int n = static_cast<int>((*req.gu)[SGP_GU_POPULATION]);
    std::vector<int> level_out;
    int final_out = 0;
    const int size = device_buffers::gaOutputLayout(req, n, &level_out, &final_out);
    if (n > SGP_HLS_GA_MAX_POP || (*req.gu)[SGP_GU_NUM_ANCHORS] > SGP_GA_MAX_ANCHORS || size > 65536)
    {
      return false;  // beyond the kernel's BRAM: the host GA runs it, with the same outcome
    }
    if (gu_host_ != *req.gu)
    {
      gu_host_ = *req.gu;
      gu_.write(gu_host_.data(), gu_host_.size() * sizeof(sgp_u32), 0);
      gu_.sync(XCL_BO_SYNC_BO_TO_DEVICE);
      ++transfers_;
    }
    std::vector<double> gd(SGP_GD_SIZE, 0.0);
    std::copy(req.gd->begin(), req.gd->end(), gd.begin());
    if (gd_host_ != gd)
    {
      gd_host_ = gd;
      gd_.write(gd_host_.data(), gd_host_.size() * sizeof(double), 0);
      gd_.sync(XCL_BO_SYNC_BO_TO_DEVICE);
      ++transfers_;
    }
    while (run_in_.size() < req.levels.size())
    {
      run_in_.emplace_back(device_, SGP_GA_RUN_IN_SIZE(1024) * sizeof(double), ga_.group_id(4));
      run_in_host_.emplace_back();
    }
    for (std::size_t l = 0; l < req.levels.size(); ++l)
    {
      const GaLevelRequest& lv = req.levels[l];
      int num_seeds = 0;
      const std::vector<double> in = device_buffers::gaRunInput(req, l, n, &num_seeds);
      if (run_in_host_[l] != in)
      {
        run_in_host_[l] = in;
        run_in_[l].write(in.data(), in.size() * sizeof(double), 0);
        run_in_[l].sync(XCL_BO_SYNC_BO_TO_DEVICE, in.size() * sizeof(double), 0);
        ++transfers_;
      }
      xrt::bo& labels = labelsFor(lv);
      xrt::run run = ga_(cfg_, labels, gu_, gd_, run_in_[l], num_seeds, l > 0 ? 1 : 0, lv.run, lv.generations,
                         lv.stop_fitness, setup_.pointsPerCamera(), out_, level_out[l], final_out);
      const auto state = run.wait(std::chrono::milliseconds(opt_.timeout_ms));
      if (state != ERT_CMD_STATE_COMPLETED)
      {
        throw BackendUnavailable("xrt_ga: GA run did not complete within " + std::to_string(opt_.timeout_ms) +
                                 " ms (state " + std::to_string(static_cast<int>(state)) + ")");
      }
    }
    std::vector<double> res(static_cast<std::size_t>(size));
    out_.sync(XCL_BO_SYNC_BO_FROM_DEVICE, res.size() * sizeof(double), 0);
    out_.read(res.data(), res.size() * sizeof(double), 0);
    ++transfers_;
    device_buffers::unpackGaOutcome(req, res, level_out, final_out, n, setup_, out);
    // The fitness kernel's on-chip labels were replaced by the GA's levels: its next run reloads the last
    // level's (single poses are scored on the host, HostScoresSinglePoses).
    pending_labels_ = device_buffers::packLabels(setup_, *req.levels.back().left, *req.levels.back().right);
    return true;
  }

 private:
  xrt::bo& labelsFor(const GaLevelRequest& lv)
  {
    for (auto& c : cache_)
    {
      if (lv.labels_id != 0 && c.first == lv.labels_id)
      {
        return c.second;
      }
    }
    if (cache_.size() >= 6)
    {
      cache_.erase(cache_.begin());
    }
    const std::vector<std::uint8_t> l = device_buffers::packLabels(setup_, *lv.left, *lv.right);
    cache_.emplace_back(lv.labels_id, xrt::bo(device_, 2 * SGP_MAX_WIDTH * SGP_MAX_HEIGHT, ga_.group_id(1)));
    cache_.back().second.write(l.data(), l.size(), 0);
    cache_.back().second.sync(XCL_BO_SYNC_BO_TO_DEVICE, l.size(), 0);
    ++transfers_;
    return cache_.back().second;
  }

  xrt::kernel ga_;
  xrt::bo gu_, gd_, out_;
  std::vector<xrt::bo> run_in_;
  std::vector<std::vector<double>> run_in_host_;
  std::vector<std::uint32_t> gu_host_;
  std::vector<double> gd_host_;
  std::vector<std::pair<std::uint64_t, xrt::bo>> cache_;
};
}  // namespace

std::unique_ptr<FitnessBackend> makeXrtBackend(const XrtOptions& o) { return std::make_unique<XrtBackend>(o); }
std::unique_ptr<FitnessBackend> makeXrtGaBackend(const XrtOptions& o)
{
  return std::make_unique<HostScoresSinglePoses<XrtGaBackend>>(o);
}

}  // namespace stereo_ga_pose
