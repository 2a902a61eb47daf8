#include <gtest/gtest.h>

#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/genetic_search.h"
#include "stereo_ga_pose/core/pose_estimator.h"
#include "test_util.h"

using namespace stereo_ga_pose;

TEST(Pose, VectorPartKeepsWNonNegative)
{
  const Eigen::Quaterniond q = Pose::quaternionFromVectorPart(Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_NEAR(q.w(), std::sqrt(1 - 0.14), 1e-12);
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  const Eigen::Quaterniond big = Pose::quaternionFromVectorPart(Eigen::Vector3d(2, 0, 0));
  EXPECT_DOUBLE_EQ(big.w(), 0.0);
  EXPECT_DOUBLE_EQ(big.x(), 1.0);
  const Eigen::Quaterniond neg(-0.8, 0.6, 0, 0);
  EXPECT_TRUE(Pose::vectorPart(neg).isApprox(Eigen::Vector3d(-0.6, 0, 0)));
  EXPECT_NEAR(rotationDistance(neg, Eigen::Quaterniond(0.8, -0.6, 0, 0)), 0.0, 1e-7);
}

TEST(SearchSpace, FrustumDecodesInView)
{
  SearchSpace s;
  s.mode = SearchSpace::Mode::Frustum;
  const Pose p = s.decode({0.2, -0.1, 0.8, 0.0, 0.0, 0.0});
  EXPECT_TRUE(p.t.isApprox(Eigen::Vector3d(0.16, -0.08, 0.8)));
  const auto g = s.encode(p);
  EXPECT_NEAR(g[0], 0.2, 1e-12);
  EXPECT_NEAR(g[1], -0.1, 1e-12);
  Pose far = p;
  far.t.z() = 9.0;
  EXPECT_DOUBLE_EQ(s.encode(far)[2], s.hi[2]) << "encoding clamps into the space";
}

namespace
{
struct Frame
{
  ObjectModel model = defaultModel();
  StereoRenderer renderer{model, RenderOptions()};
  cv::Mat left, right;
  Pose truth;
  Frame()
  {
    std::mt19937_64 rng(21);
    truth = renderer.randomPose(rng, 0.5, 1.0, 30.0);
    renderer.render(truth, SceneExtras(), 1, &left, &right);
  }
};
}  // namespace

TEST(GeneticSearch, DeterministicForASeed)
{
  Frame f;
  for (const EstimatorParams& params : {unbudgeted(), EstimatorParams::paperPreset()})
  {
    const auto pa = makePoseEstimator(f.model, f.renderer.rig(), params);
    const auto pb = makePoseEstimator(f.model, f.renderer.rig(), params);
    PoseEstimator &a = *pa, &b = *pb;
    const PoseEstimate ea = a.estimate(f.left, f.right, PixelOrder::BGR);
    const PoseEstimate eb = b.estimate(f.left, f.right, PixelOrder::BGR);
    EXPECT_EQ(ea.pose.t, eb.pose.t);
    EXPECT_EQ(ea.pose.q.coeffs(), eb.pose.q.coeffs());
    EXPECT_EQ(ea.fitness, eb.fitness);
    EXPECT_EQ(ea.generations, eb.generations);
    a.reset();
    const PoseEstimate again = a.estimate(f.left, f.right, PixelOrder::BGR);
    EXPECT_EQ(again.pose.t, ea.pose.t) << "reset() restarts the random stream";
  }
}

TEST(GeneticSearch, SeedChangesTheSearch)
{
  Frame f;
  EstimatorParams p1 = EstimatorParams::paperPreset(), p2 = EstimatorParams::paperPreset();
  p2.ga.seed = 99;
  const auto pa = makePoseEstimator(f.model, f.renderer.rig(), p1),
             pb = makePoseEstimator(f.model, f.renderer.rig(), p2);
  PoseEstimator &a = *pa, &b = *pb;
  EXPECT_NE(a.estimate(f.left, f.right, PixelOrder::BGR).pose.t, b.estimate(f.left, f.right, PixelOrder::BGR).pose.t);
  // With the defaults, the refined answer hardly depends on the seed.
  EstimatorParams d1, d2;
  d2.ga.seed = 99;
  const auto pc = makePoseEstimator(f.model, f.renderer.rig(), d1),
             pd = makePoseEstimator(f.model, f.renderer.rig(), d2);
  PoseEstimator &c = *pc, &d = *pd;
  EXPECT_LT((c.estimate(f.left, f.right, PixelOrder::BGR).pose.t - d.estimate(f.left, f.right, PixelOrder::BGR).pose.t)
                .norm(),
            0.002);
}

TEST(GeneticSearch, FitnessNeverDecreasesWithElitism)
{
  Frame f;
  auto backend = makeBackend(namedBackend("cpu"));
  backend->configure(EvaluationSetup::build(f.model, f.renderer.rig()));
  const LabelImage l = classify(f.left, PixelOrder::BGR, f.model.colors);
  const LabelImage r = classify(f.right, PixelOrder::BGR, f.model.colors);
  backend->upload(l, r);
  GaParams gp = GaParams::paperPreset();
  GeneticSearch ga(gp, *backend);
  const auto estp = makePoseEstimator(f.model, f.renderer.rig(), EstimatorParams());
  PoseEstimator& est = *estp;
  const GeneticSearch::Result res = ga.run(est.coldSpace(), 50);
  ASSERT_EQ(res.best_per_generation.size(), 51u);
  EXPECT_EQ(res.generations, 50);
  for (std::size_t i = 1; i < res.best_per_generation.size(); ++i)
  {
    EXPECT_GE(res.best_per_generation[i], res.best_per_generation[i - 1]);
  }
  EXPECT_EQ(ga.population().size(), 40u);
  EXPECT_DOUBLE_EQ(ga.populationFitness()[0], res.fitness);
  EXPECT_DOUBLE_EQ(fitnessFromCounts(res.counts), res.fitness);
}

TEST(GaParams, ValidationNamesTheField)
{
  GaParams p;
  p.population = 2;
  expectError<ConfigError>([&] { p.validate("params.yaml"); }, {"params.yaml", "ga.population"});
  p = GaParams();
  p.elite = p.population;
  expectError<ConfigError>([&] { p.validate("x"); }, {"ga.elite"});
  p = GaParams();
  p.bits_per_gene = 40;
  expectError<ConfigError>([&] { p.validate("x"); }, {"ga.bits_per_gene"});
}
