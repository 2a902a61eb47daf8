// Device backends up to the boundary of this machine: the FPGA kernel's C++ (C simulation) and OpenCL on
// PoCL give the CPU reference's counts; XRT, which has no board here, fails at each step with a specific
// reason and the estimator falls back to the CPU and keeps producing poses.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "stereo_ga_pose/backends/device_backends.h"
#include "stereo_ga_pose/backends/device_buffers.h"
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

void setEnv(const char* k, const char* v)
{
  if (v)
  {
    ::setenv(k, v, 1);
  }
  else
  {
    ::unsetenv(k);
  }
}
}  // namespace

TEST(HlsKernel, CSimulationGivesTheReferenceCounts)
{
  Scene s;
  auto b = makeBackend("hls_csim");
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

TEST(OpenCl, PoclGivesTheReferenceCounts)
{
  Scene s;
  OpenClOptions o;
  o.device_type = "any";
  std::unique_ptr<FitnessBackend> b;
  try
  {
    b = makeOpenClBackend(o);
  }
  catch (const BackendUnavailable& e)
  {
    FAIL() << "PoCL is installed by the test command, so OpenCL must start here: " << e.what();
  }
  expectReferenceCounts(*b, s);
  DeviceTiming t;
  ASSERT_TRUE(deviceTiming(*b, &t));
  EXPECT_GT(t.compute_ms, 0.0);
}

TEST(OpenCl, BadKernelFolderAndBuildErrorsAreSpecific)
{
  OpenClOptions o;
  o.kernel_dir = "/nonexistent/kernels";
  expectError<BackendUnavailable>([&] { makeOpenClBackend(o); }, {"/nonexistent/kernels/sgp_fitness.cl"});
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "sgp_bad_kernel";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "sgp_fitness.cl") << "__kernel void sgp_fitness(__global int* x) { this is not C; }\n";
  o.kernel_dir = dir.string();
  expectError<BackendUnavailable>([&] { makeOpenClBackend(o); }, {"build log"});
  o = OpenClOptions();
  o.device_type = "quantum";
  expectError<BackendUnavailable>([&] { makeOpenClBackend(o); }, {"quantum"});
}

TEST(Xrt, EachFailureIsSpecificAndFallsBackToTheCpu)
{
  const char* saved_xrt = std::getenv("XILINX_XRT");
  const char* saved_emu = std::getenv("XCL_EMULATION_MODE");
  const std::string xrt_env = saved_xrt ? saved_xrt : "", emu_env = saved_emu ? saved_emu : "";
  BackendOptions o;
  o.name = "xrt";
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
  setEnv("XILINX_XRT", nullptr);
  setEnv("XCL_EMULATION_MODE", nullptr);
  c = selectBackend(o);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("XILINX_XRT is not set"), std::string::npos) << c.reason;
  // XILINX_XRT set but no board.
  setEnv("XILINX_XRT", "/usr");
  c = selectBackend(o);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("xrt: cannot"), std::string::npos) << c.reason;
  // An emulated device with an invalid xclbin.
  setEnv("XCL_EMULATION_MODE", "sw_emu");
  c = selectBackend(o);
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("xrt: cannot"), std::string::npos) << c.reason;
  setEnv("XILINX_XRT", saved_xrt ? xrt_env.c_str() : nullptr);
  setEnv("XCL_EMULATION_MODE", saved_emu ? emu_env.c_str() : nullptr);
}

TEST(Xrt, EstimatorKeepsProducingPosesOnTheFallback)
{
  Scene s;
  EstimatorParams p;
  p.backend = "xrt";
  p.xrt.xclbin = "/nonexistent/sgp.xclbin";
  PoseEstimator est(s.model, s.renderer.rig(), p);
  EXPECT_EQ(est.backend().name(), "cpu");
  EXPECT_NE(est.backendReason().find("falling back to the CPU"), std::string::npos) << est.backendReason();
  std::mt19937_64 rng(2);
  const Pose truth = s.renderer.randomPose(rng, 0.5, 1.0, 30.0);
  cv::Mat l, r;
  s.renderer.render(truth, SceneExtras(), 1, &l, &r);
  const PoseEstimate e = est.estimate(l, r, PixelOrder::BGR);
  EXPECT_TRUE(e.valid);
  EXPECT_EQ(e.backend, "cpu");
  EXPECT_LT((e.pose.t - truth.t).norm(), 0.003);
}

TEST(Fallback, ADeviceFailingWhileRunningHandsOverToTheCpu)
{
  Scene s;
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
  EXPECT_NE(backendFailure(*c.backend).find("label image"), std::string::npos) << backendFailure(*c.backend);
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

TEST(Selection, AutoNeverPicksOpenClOnTheCpu)
{
  BackendOptions o;
  o.name = "auto";
  const BackendChoice c = selectBackend(o);
  // This machine has PoCL (a CPU device) and no GPU or board: auto must settle on the CPU backend.
  EXPECT_EQ(c.backend->name(), "cpu");
  EXPECT_NE(c.reason.find("auto"), std::string::npos) << c.reason;
  o.name = "warp";
  expectError<ConfigError>([&] { selectBackend(o); }, {"warp", "opencl", "auto"});
}
