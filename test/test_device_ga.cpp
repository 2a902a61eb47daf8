// The whole GA on a device: one counter-based random stream and one C source of the operators
// (kernel/sgp_ga.h), so a device GA breeds the host GA's populations to the bit. Each device GA built here
// (opencl_ga on PoCL, hls_ga_csim) is compared with the host GA on rendered frames: every population, every
// generation's best, every estimate, cold and tracking; and its transfers per frame are counted.
#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <random>

#include "sgp_ga.h"
#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/cpu_reference.h"
#include "stereo_ga_pose/core/pose_estimator.h"
#include "stereo_ga_pose/core/search_strategy.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
// The device GA `name`, or null with the reason (no OpenCL device here).
std::unique_ptr<FitnessBackend> deviceGa(const std::string& name, std::string* why)
{
  BackendOptions o = namedBackend(name);
  // scripts/gpu_check.sh sets gpu: the GPU's platform rather than the first one (PoCL's CPU device).
  const char* type = std::getenv("SGP_TEST_OPENCL_DEVICE_TYPE");
  o.opencl.device_type = type ? type : "any";
  try
  {
    return makeBackend(o);
  }
  catch (const std::exception& e)
  {
    *why = e.what();
    return nullptr;
  }
}

std::vector<std::string> deviceGaNames()
{
  std::vector<std::string> out;
  for (const BackendInfo& b : listBackends())
  {
    if (b.built && (b.name == "opencl_ga" || b.name == "hls_ga_csim"))
    {
      out.push_back(b.name);
    }
  }
  return out;
}

struct Frame
{
  cv::Mat left, right;
  Pose truth;
};

// Rendered frames: independent poses, then a slow sequence (for tracking).
std::vector<Frame> frames(const StereoRenderer& r, int independent, int sequence)
{
  std::mt19937_64 rng(23);
  std::vector<Frame> out;
  for (int i = 0; i < independent; ++i)
  {
    Frame f;
    f.truth = r.randomPose(rng, 0.5, 1.1, 40.0);
    r.render(f.truth, SceneExtras(), i, &f.left, &f.right);
    out.push_back(f);
  }
  Pose p = r.randomPose(rng, 0.6, 0.9, 30.0);
  for (int i = 0; i < sequence; ++i)
  {
    Frame f;
    p.t += Eigen::Vector3d(0.004, -0.003, 0.006);
    p.q = (Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY())) * p.q).normalized();
    f.truth = p;
    r.render(p, SceneExtras(), 100 + i, &f.left, &f.right);
    out.push_back(f);
  }
  return out;
}

// Runs `check` on each device GA this build has and this machine can start (a skip line for the others);
// returns how many ran.
int forEachDeviceGa(const std::function<void(const std::string&, std::unique_ptr<FitnessBackend>)>& check)
{
  int ran = 0;
  for (const std::string& name : deviceGaNames())
  {
    std::string why;
    std::unique_ptr<FitnessBackend> dev = deviceGa(name, &why);
    if (!dev)
    {
      std::cout << "[ SKIPPED  ] " << name << ": " << why << "\n";
      continue;
    }
    check(name, std::move(dev));
    ++ran;
  }
  return ran;
}

void expectSameEstimate(const PoseEstimate& a, const PoseEstimate& b, const std::string& what)
{
  EXPECT_EQ(a.valid, b.valid) << what;
  EXPECT_EQ(a.tracked, b.tracked) << what;
  EXPECT_EQ(a.generations, b.generations) << what;
  EXPECT_EQ(a.fitness, b.fitness) << what;
  EXPECT_EQ(a.counts, b.counts) << what;
  for (int k = 0; k < 3; ++k)
  {
    EXPECT_EQ(a.pose.t[k], b.pose.t[k]) << what << " t[" << k << "]";
  }
  EXPECT_EQ(a.pose.q.coeffs(), b.pose.q.coeffs()) << what;
}
}  // namespace

TEST(DeviceGa, PhiloxGivesTheKnownAnswers)
{
  // Random123's known-answer vectors for Philox4x32-10: counter, key, output.
  const std::uint32_t kat[3][10] = {{0, 0, 0, 0, 0, 0, 0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8},
                                    {0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0x408f276d,
                                     0x41c83b0e, 0xa20bc7c6, 0x6d5451fd},
                                    {0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344, 0xa4093822, 0x299f31d0, 0xd16cfe09,
                                     0x94fdcceb, 0x5001e420, 0x24126ea1}};
  for (const auto& v : kat)
  {
    std::uint32_t out[4];
    sgp_philox4x32_10(v, v[4], v[5], out);
    for (int k = 0; k < 4; ++k)
    {
      EXPECT_EQ(out[k], v[6 + k]) << "word " << k;
    }
  }
}

TEST(DeviceGa, MutationGapsHaveTheirDistribution)
{
  // The threshold table replaces log(1 - u) / log(1 - p): the mean gap between flips stays (1 - p) / p.
  GaParams gp;
  gp.mutation_rate = 0.02;
  CpuReferenceBackend none;
  GeneticSearch ga(gp, none);
  const std::vector<std::uint32_t>& gu = ga.packedIntegers();
  sgp_rng r;
  sgp_rng_init(&r, 1, 2, 3, 4, 5);
  double sum = 0.0;
  const int n = 200000;
  int capped = 0;
  for (int i = 0; i < n; ++i)
  {
    const int g = sgp_flip_gap(&r, gu.data());
    capped += g == static_cast<int>(gu[SGP_GU_TOTAL_BITS]);
    sum += g;
  }
  // Capped at total_bits = 84: E[min(G, 84)] = (1 - p)/p (1 - (1 - p)^84) = 49 x 0.8171 = 40.04.
  EXPECT_NEAR(sum / n, 40.04, 0.3);
  EXPECT_NEAR(static_cast<double>(capped) / n, std::pow(0.98, 84), 0.005);
}

TEST(DeviceGa, EveryDeviceGaBreedsTheHostGasPopulations)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  const std::vector<Frame> fs = frames(renderer, 2, 0);
  const int compared = forEachDeviceGa(
      [&](const std::string& name, std::unique_ptr<FitnessBackend> dev)
      {
        dev->configure(setup);
        CpuFastBackend cpu(1);
        cpu.configure(setup);
        EstimatorParams params;
        GaParams gp = params.ga;
        gp.seed = 99;
        GeneticSearch host(gp, cpu), device(gp, *dev);
        std::vector<Eigen::Vector3d> anchors;
        for (const auto& s : model.spheres)
        {
          anchors.push_back(s.center);
        }
        host.setAnchors(anchors);
        device.setAnchors(anchors);
        LabelIds ids;
        for (std::size_t fi = 0; fi < fs.size(); ++fi)
        {
          const Frame& f = fs[fi];
          const StereoLabels exact(classify(f.left, PixelOrder::BGR, model.colors),
                                   classify(f.right, PixelOrder::BGR, model.colors), ids.next());
          const std::vector<StereoLabels> pyramid =
              buildLabelPyramid(exact, params.dilation_px, model.colors.size(), ids);
          GaRequest req;
          req.gu = &host.packedIntegers();
          req.gd = &host.packedReals();
          for (std::size_t l = 0; l < pyramid.size(); ++l)
          {
            GaLevelRequest lv;
            lv.left = &pyramid[l].left;
            lv.right = &pyramid[l].right;
            lv.labels_id = pyramid[l].id;
            lv.space = packSpace(coldSearchSpace(params, renderer.rig()));
            lv.generations = 20;
            lv.stop_fitness = l + 1 < pyramid.size() ? 2.0 : 0.45;
            lv.run = host.reserveRuns(1);
            req.levels.push_back(lv);
          }
          // Seeds too: the truth and a shifted copy, as tracking would give them.
          Pose shifted = f.truth;
          shifted.t.x() += 0.01;
          req.seeds = {host.encode(req.levels[0].space, f.truth), host.encode(req.levels[0].space, shifted)};
          LabelledScorer scorer(cpu);
          const GaOutcome want =
              host.runOnHost(req, [&](const GaLevelRequest& l) { scorer.use(*l.left, *l.right, l.labels_id); });
          GaOutcome got;
          const long before = dev->transfers();
          ASSERT_TRUE(dev->runGeneticSearch(req, &got)) << name << " handed the request back";
          ASSERT_EQ(got.levels.size(), want.levels.size());
          for (std::size_t l = 0; l < want.levels.size(); ++l)
          {
            EXPECT_EQ(got.levels[l].generations, want.levels[l].generations) << name << " level " << l;
            EXPECT_EQ(got.levels[l].best_fitness, want.levels[l].best_fitness) << name << " level " << l;
            EXPECT_EQ(got.levels[l].best_genome, want.levels[l].best_genome) << name << " level " << l;
          }
          EXPECT_EQ(got.population, want.population) << name;
          EXPECT_EQ(got.fitness, want.fitness) << name;
          EXPECT_EQ(got.best_counts, want.best_counts) << name;
          EXPECT_GT(want.fitness.front(), 0.3) << "the search found the marker";
          // Transfers: each level's labels once, the seeds and space, one read (the configuration only once).
          if (fi > 0)
          {
            EXPECT_LE(dev->transfers() - before, static_cast<long>(pyramid.size()) + 2) << name;
          }
        }
      });
  if (compared == 0)
  {
    GTEST_SKIP() << "no device GA usable here";
  }
}

TEST(DeviceGa, EveryDeviceGaGivesTheCpusEstimatesColdAndTracking)
{
  const ObjectModel model = defaultModel();
  StereoRenderer renderer(model, RenderOptions());
  const std::vector<Frame> fs = frames(renderer, testShort() ? 2 : 4, testShort() ? 4 : 8);
  const int compared = forEachDeviceGa(
      [&](const std::string& name, std::unique_ptr<FitnessBackend> dev)
      {
        EstimatorParams params = unbudgeted();  // a budget would cut the slower backend's search elsewhere
        params.tracking.enabled = true;
        PoseEstimator cpu(model, renderer.rig(), params, makeBackend(namedBackend("cpu")));
        PoseEstimator device(model, renderer.rig(), params, std::move(dev));
        const int independent = testShort() ? 2 : 4;
        for (std::size_t i = 0; i < fs.size(); ++i)
        {
          if (static_cast<int>(i) <= independent)
          {
            cpu.reset();  // independent pairs, then the sequence starts cold on both
            device.reset();
          }
          const long before = device.backend().transfers();
          const PoseEstimate a = cpu.estimate(fs[i].left, fs[i].right, PixelOrder::BGR);
          const PoseEstimate b = device.estimate(fs[i].left, fs[i].right, PixelOrder::BGR);
          expectSameEstimate(a, b, name + " frame " + std::to_string(i));
          EXPECT_EQ(b.backend, name);
          EXPECT_TRUE(b.valid) << name << " frame " << i;
          EXPECT_EQ(b.tracked, static_cast<int>(i) > independent) << name << " frame " << i;
          if (i == 0)
          {
            continue;  // the first frame also writes the configuration
          }
          // At most 2 + levels per frame, against about 2 x generations for a fitness-only device; a
          // restarted cold search adds one read per further attempt.
          const int attempts = b.tracked ? 1 : (b.generations + params.ga.generations - 1) / params.ga.generations;
          EXPECT_LE(device.backend().transfers() - before,
                    2 + static_cast<long>(params.dilation_px.size()) + (attempts - 1))
              << name << " frame " << i;
        }
      });
  if (compared == 0)
  {
    GTEST_SKIP() << "no device GA usable here";
  }
}
