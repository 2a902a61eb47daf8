// Device backends up to the boundary of this machine: the FPGA kernel's C++ (C simulation) and OpenCL (PoCL
// here) give the CPU reference's counts; XRT, which has no board here, fails at each step with a specific
// reason and the estimator falls back to the CPU and keeps producing poses. A build without OpenCL or XRT
// skips their tests and checks that the registry says why they are missing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

#include "stereo_ga_pose/backends/device_buffers.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/pose_estimator.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
struct Scene
{
  ObjectModel model = defaultModel();
  StereoRenderer renderer{model, RenderOptions()};
  EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
};

// Counts of `backend` against the reference on rendered frames (with same-hue clutter, the red window
// wrapping through 0) and random populations near, around and far from the truth (far ones leave the image).
void expectReferenceCounts(FitnessBackend& backend, const Scene& s)
{
  backend.configure(s.setup);
  std::mt19937_64 rng(17);
  for (int frame = 0; frame < 3; ++frame)
  {
    RenderOptions ro;
    ro.distractors = 2 * frame;
    StereoRenderer r(s.model, ro);
    const Pose truth = r.randomPose(rng, 0.5, 1.0, 45.0);
    cv::Mat l, rr;
    r.render(truth, r.randomExtras(truth, rng), frame, &l, &rr);
    const LabelImage lab[2] = {classify(l, PixelOrder::BGR, s.model.colors),
                               classify(rr, PixelOrder::BGR, s.model.colors)};
    backend.upload(lab[0], lab[1]);
    const std::vector<Pose> poses = posesAround(truth, rng, {{150, 0.004}, {150, 0.05}, {100, 0.8}});
    std::vector<StereoCounts> got;
    backend.evaluate(poses, got);
    ASSERT_EQ(got.size(), poses.size());
    int scoring = 0, outside = 0;
    for (std::size_t i = 0; i < poses.size(); ++i)
    {
      std::vector<EvaluationPoint> pts;
      const StereoCounts want = countPose(s.setup, lab, poses[i], &pts);
      ASSERT_EQ(got[i], want) << backend.name() << " frame " << frame << " pose " << i;
      scoring += want.cam[0].inner_hits > 0;
      for (const auto& p : pts)
      {
        outside += !p.in_image;
      }
    }
    EXPECT_GT(scoring, 100);
    EXPECT_GT(outside, 1000) << "points outside the image must be covered";
  }
}

// Sets (or unsets, for null) an environment variable for the scope, and restores it however the test ends.
class ScopedEnv
{
 public:
  explicit ScopedEnv(const char* key) : key_(key)
  {
    const char* v = std::getenv(key);
    had_ = v != nullptr;
    old_ = v ? v : "";
  }
  ~ScopedEnv()
  {
    if (had_)
    {
      ::setenv(key_.c_str(), old_.c_str(), 1);
    }
    else
    {
      ::unsetenv(key_.c_str());
    }
  }
  void set(const char* v) const
  {
    if (v)
    {
      ::setenv(key_.c_str(), v, 1);
    }
    else
    {
      ::unsetenv(key_.c_str());
    }
  }

 private:
  std::string key_, old_;
  bool had_ = false;
};

#ifdef SGP_HAVE_OPENCL
// The OpenCL backend on this machine's first device, or a skip saying why there is none (no ICD, no device).
std::unique_ptr<FitnessBackend> openClOrSkip(std::string* why)
{
  BackendOptions o = namedBackend("opencl");
  o.opencl.device_type = "any";
  try
  {
    return makeBackend(o);
  }
  catch (const BackendUnavailable& e)
  {
    *why = e.what();
    return nullptr;
  }
}
#endif
}  // namespace

TEST(Registry, ListsEveryBackendAndWhyOneIsMissing)
{
  std::map<std::string, BackendInfo> by_name;
  for (const auto& b : listBackends())
  {
    by_name[b.name] = b;
  }
  for (const char* n : {"cpu", "cpu_reference", "hls_csim", "opencl", "xrt"})
  {
    ASSERT_TRUE(by_name.count(n)) << n;
  }
  EXPECT_TRUE(by_name["cpu"].built && by_name["cpu_reference"].built && by_name["hls_csim"].built);
#ifdef SGP_HAVE_OPENCL
  EXPECT_TRUE(by_name["opencl"].built);
#else
  EXPECT_FALSE(by_name["opencl"].built);
  EXPECT_NE(by_name["opencl"].description.find("SGP_WITH_OPENCL"), std::string::npos);
  const BackendChoice c = selectBackend(namedBackend("opencl"));
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("not built"), std::string::npos) << c.reason;
  expectError<ConfigError>([] { makeBackend(namedBackend("opencl")); }, {"opencl", "not built"});
#endif
#ifdef SGP_HAVE_XRT
  EXPECT_TRUE(by_name["xrt"].built);
#else
  EXPECT_FALSE(by_name["xrt"].built);
  EXPECT_NE(by_name["xrt"].description.find("SGP_WITH_XRT"), std::string::npos);
#endif
  EXPECT_EQ(hostBackends(), (std::vector<std::string>{"cpu", "cpu_reference", "hls_csim", "hls_ga_csim"}));
}

TEST(HlsKernel, CSimulationGivesTheReferenceCounts)
{
  Scene s;
  auto b = makeBackend(namedBackend("hls_csim"));
  expectReferenceCounts(*b, s);
}

TEST(HlsKernel, PackedBuffersHaveTheKernelLayout)
{
  Scene s;
  const std::vector<double> cfg = device_buffers::packConfig(s.setup);
  EXPECT_EQ(cfg[0], 4.0);   // spheres
  EXPECT_EQ(cfg[1], 24.0);  // inner points
  EXPECT_EQ(cfg[2], 24.0);
  EXPECT_EQ(cfg[3], 600.0);                    // left P[0][0]
  EXPECT_NEAR(cfg[3 + 17 + 3], -60.0, 1e-12);  // right P[0][3] = -fx * baseline
  EXPECT_NEAR(cfg[3 + 17 + 12], 0.1, 1e-12);   // right optical centre x
  ObjectModel big = s.model;
  big.sampling.inner_points = 100;
  expectError<ConfigError>([&] { device_buffers::packConfig(EvaluationSetup::build(big, s.renderer.rig())); },
                           {"at most"});
}

#ifdef SGP_HAVE_OPENCL
TEST(OpenCl, GivesTheReferenceCounts)
{
  Scene s;
  std::string why;
  auto b = openClOrSkip(&why);
  if (!b)
  {
    GTEST_SKIP() << "no usable OpenCL device here: " << why;
  }
  expectReferenceCounts(*b, s);
  DeviceTiming t;
  ASSERT_TRUE(b->deviceTiming(&t));
  EXPECT_GT(t.compute_ms, 0.0);
}

TEST(OpenCl, FindsItsKernelInTheShareDirectoryNotTheSourceTree)
{
  std::string why;
  if (!openClOrSkip(&why))
  {
    GTEST_SKIP() << "no usable OpenCL device here: " << why;
  }
  // The kernel is found through SGP_SHARE_DIR / the library's share directory, never a compiled-in path.
  ScopedEnv share("SGP_SHARE_DIR");
  share.set("/nonexistent/share");
  BackendOptions o = namedBackend("opencl");
  expectError<BackendUnavailable>([&] { makeBackend(o); }, {"SGP_SHARE_DIR", "/nonexistent/share"});
}

TEST(OpenCl, BadKernelFolderAndBuildErrorsAreSpecific)
{
  std::string why;
  if (!openClOrSkip(&why))
  {
    GTEST_SKIP() << "no usable OpenCL device here: " << why;
  }
  BackendOptions o = namedBackend("opencl");
  o.opencl.kernel_dir = "/nonexistent/kernels";
  expectError<BackendUnavailable>([&] { makeBackend(o); }, {"/nonexistent/kernels/sgp_fitness.cl"});
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "sgp_bad_kernel";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "sgp_fitness.cl") << "__kernel void sgp_fitness(__global int* x) { this is not C; }\n";
  o.opencl.kernel_dir = dir.string();
  expectError<BackendUnavailable>([&] { makeBackend(o); }, {"build log"});
  o = namedBackend("opencl");
  o.opencl.device_type = "quantum";
  expectError<BackendUnavailable>([&] { makeBackend(o); }, {"quantum"});
}
#endif

#ifdef SGP_HAVE_XRT
class XrtHosts : public ::testing::TestWithParam<const char*>
{
};

// Both XRT hosts (the fitness kernel, xrt, and the whole GA, xrt_ga) meet the same boundary here.
INSTANTIATE_TEST_SUITE_P(Xrt, XrtHosts, ::testing::Values("xrt", "xrt_ga"));

TEST_P(XrtHosts, EachFailureIsSpecificAndFallsBackToTheCpu)
{
  const ScopedEnv xrt_env("XILINX_XRT"), emu_env("XCL_EMULATION_MODE");
  BackendOptions o;
  o.name = GetParam();
  // No xclbin at all.
  BackendChoice c = selectBackend(o);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("no xclbin"), std::string::npos) << c.reason;
  // An xclbin that does not exist.
  o.xrt.xclbin = "/nonexistent/sgp.xclbin";
  c = selectBackend(o);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("/nonexistent/sgp.xclbin"), std::string::npos) << c.reason;
  // A file, but no XRT environment.
  const std::filesystem::path bad = std::filesystem::temp_directory_path() / "sgp_invalid.xclbin";
  std::ofstream(bad) << "this is not an xclbin";
  o.xrt.xclbin = bad.string();
  xrt_env.set(nullptr);
  emu_env.set(nullptr);
  c = selectBackend(o);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("XILINX_XRT is not set"), std::string::npos) << c.reason;
  // XILINX_XRT set but no board.
  xrt_env.set("/usr");
  c = selectBackend(o);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("xrt: cannot"), std::string::npos) << c.reason;
  // An emulated device with an invalid xclbin.
  emu_env.set("sw_emu");
  c = selectBackend(o);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("xrt: cannot"), std::string::npos) << c.reason;
}
#endif

TEST(Xrt, EstimatorKeepsProducingPosesOnTheFallback)
{
  Scene s;
  EstimatorParams p = unbudgeted();  // the sanitizer build is slow enough for a budget to cut the search
  p.backend = "xrt";
  p.xrt.xclbin = "/nonexistent/sgp.xclbin";
  const auto estp = makePoseEstimator(s.model, s.renderer.rig(), p);
  PoseEstimator& est = *estp;
  EXPECT_EQ(est.backend().name(), "cpu");
#ifdef SGP_HAVE_XRT
  EXPECT_NE(est.backendReason().find("falling back to the CPU"), std::string::npos) << est.backendReason();
#else
  EXPECT_NE(est.backendReason().find("not built"), std::string::npos) << est.backendReason();
#endif
  std::mt19937_64 rng(2);
  const Pose truth = s.renderer.randomPose(rng, 0.5, 1.0, 30.0);
  cv::Mat l, r;
  s.renderer.render(truth, SceneExtras(), 1, &l, &r);
  const PoseEstimate e = est.estimate(l, r, PixelOrder::BGR);
  EXPECT_TRUE(e.valid);
  EXPECT_EQ(e.backend, "cpu");
  EXPECT_LT((e.pose.t - truth.t).norm(), 0.003);
}

#ifdef SGP_HAVE_OPENCL
TEST(Fallback, ADeviceFailingWhileRunningHandsOverToTheCpu)
{
  Scene s;
  std::string why;
  if (!openClOrSkip(&why))
  {
    GTEST_SKIP() << "no usable OpenCL device here to fail while running: " << why;
  }
  BackendOptions o;
  o.name = "opencl";
  BackendChoice c = selectBackend(o);
  ASSERT_EQ(c.backend->name(), "opencl") << c.reason;
  c.backend->configure(s.setup);
  // A real failure of the device path: label images that do not match the calibration are refused by the
  // device buffers (the estimator itself never sends such images).
  LabelImage small;
  small.bits = cv::Mat::zeros(240, 320, CV_8UC1);
  c.backend->upload(small, small);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.backend->failure().find("label image"), std::string::npos) << c.backend->failure();
  // From now on the CPU answers, with its counts.
  LabelImage full;
  full.bits = cv::Mat(480, 640, CV_8UC1, cv::Scalar(0x0F));
  c.backend->upload(full, full);
  Pose p;
  p.t = Eigen::Vector3d(0, 0, 0.7);
  std::vector<StereoCounts> counts;
  c.backend->evaluate({p}, counts);
  const LabelImage both[2] = {full, full};
  EXPECT_EQ(counts.at(0), countPose(s.setup, both, p));
}
#endif

TEST(Selection, AutoNeverPicksOpenClOnTheCpu)
{
  BackendOptions o;
  o.name = "auto";
  const BackendChoice c = selectBackend(o);
  // Without an xclbin, auto takes an OpenCL GPU or accelerator when the machine has one, else the CPU
  // backend: never OpenCL on a CPU device (PoCL), which is slower than the CPU backend. The device's own type
  // says which it got, not the registry's reason line.
  EXPECT_NE(c.reason.find("auto"), std::string::npos) << c.reason;
  if (c.backend->name() == "opencl")
  {
    EXPECT_TRUE(c.backend->deviceKind() == "gpu" || c.backend->deviceKind() == "accelerator")
        << "auto chose an OpenCL " << c.backend->deviceKind() << " device: " << c.reason;
  }
  else
  {
    EXPECT_EQ(c.backend->name(), "cpu") << c.reason;
    EXPECT_EQ(c.backend->deviceKind(), "host") << c.reason;
  }
  // The check above can see a CPU device: asked for one, OpenCL (PoCL here) says so.
  BackendOptions on_cpu;
  on_cpu.name = "opencl";
  on_cpu.opencl.device_type = "cpu";
  const BackendChoice forced = selectBackend(on_cpu);
  if (forced.backend->name() == "opencl")
  {
    EXPECT_EQ(forced.backend->deviceKind(), "cpu") << forced.reason;
  }
  o.name = "warp";
  expectError<ConfigError>([&] { selectBackend(o); }, {"warp", "opencl", "auto"});
}
