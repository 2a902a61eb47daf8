// Several models in one estimator: the shared classification, each model's pose, and the exclusion rule.
#include <gtest/gtest.h>

#include <iostream>

#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/multi_pose_estimator.h"
#include "test_util.h"

namespace stereo_ga_pose
{
namespace
{
MultiPoseEstimator makeMulti(const std::vector<ObjectModel>& models, const StereoRig& rig, const EstimatorParams& p)
{
  std::vector<std::unique_ptr<PoseEstimator>> est;
  for (const ObjectModel& m : models)
  {
    est.push_back(makePoseEstimator(m, rig, p));
  }
  return MultiPoseEstimator(std::move(est));
}

struct Scene
{
  std::vector<Pose> poses;
  cv::Mat left, right;
};

std::vector<Scene> renderScenes(const std::vector<ObjectModel>& models, int count, std::uint64_t seed,
                                StereoRenderer* renderer)
{
  std::mt19937_64 rng(seed);
  std::vector<Scene> out;
  for (int i = 0; i < count; ++i)
  {
    Scene s;
    s.poses = renderer->randomApartPoses(models, rng, 0.5, 1.0, 40.0);
    renderer->setModel(sceneModel(models, s.poses));
    renderer->render(Pose(), renderer->randomExtras(Pose(), rng), seed * 1000 + i, &s.left, &s.right);
    out.push_back(s);
  }
  return out;
}

bool close(const PoseEstimate& e, const Pose& truth)
{
  return (e.pose.t - truth.t).norm() < 0.01 && degBetween(e.pose, truth) < 5.0;
}
}  // namespace

TEST(MultiModel, TwoDifferentMarkersEachFoundInOneClassification)
{
  const ObjectModel a = defaultModel(), b = ObjectModel::loadFile(sourcePath("config/model_tool.yaml"));
  StereoRenderer renderer(a, RenderOptions());
  MultiPoseEstimator multi = makeMulti({a, b}, renderer.rig(), unbudgeted());
  ASSERT_EQ(multi.colors().size(), 8u);  // four hues each, none shared
  EXPECT_EQ(multi.unionBit(1, 0), 4);
  const int n = testShort() ? 3 : 8;
  int found[2] = {0, 0};
  for (const Scene& s : renderScenes({a, b}, n, 11, &renderer))
  {
    multi.reset();
    const std::vector<PoseEstimate> e = multi.estimate(s.left, s.right, PixelOrder::BGR);
    ASSERT_EQ(e.size(), 2u);
    for (int m = 0; m < 2; ++m)
    {
      found[m] += e[m].valid && close(e[m], s.poses[m]);
      EXPECT_FALSE(e[m].valid && !close(e[m], s.poses[m])) << "model " << m << " valid but wrong";
      EXPECT_FALSE(e[m].excluded);  // no colour shared: nothing to exclude
    }
  }
  EXPECT_GE(found[0], n - 1);
  EXPECT_GE(found[1], n - 1);
}

TEST(MultiModel, OneModelIsThatModelsEstimator)
{
  const ObjectModel a = defaultModel();
  StereoRenderer renderer(a, RenderOptions());
  std::mt19937_64 rng(5);
  const Pose truth = renderer.randomPose(rng, 0.5, 1.0, 40.0);
  cv::Mat l, r;
  renderer.render(truth, SceneExtras(), 5, &l, &r);
  MultiPoseEstimator multi = makeMulti({a}, renderer.rig(), unbudgeted());
  auto single = makePoseEstimator(a, renderer.rig(), unbudgeted());
  const PoseEstimate s = single->estimate(l, r, PixelOrder::BGR);
  const std::vector<PoseEstimate> m = multi.estimate(l, r, PixelOrder::BGR);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].fitness, s.fitness);
  EXPECT_TRUE(m[0].pose.t.isApprox(s.pose.t, 0.0));
}

TEST(MultiModel, SharedColoursNoBallClaimedTwice)
{
  // The default marker and a kite of the same four colour classes: every ball could serve either model.
  const ObjectModel a = defaultModel(), b = ObjectModel::loadFile(sourcePath("config/model_4ball_kite.yaml"));
  StereoRenderer renderer(a, RenderOptions());
  MultiPoseEstimator multi = makeMulti({a, b}, renderer.rig(), unbudgeted());
  ASSERT_EQ(multi.colors().size(), 4u);
  const int n = testShort() ? 3 : 8;
  int found[2] = {0, 0}, excluded = 0;
  for (const Scene& s : renderScenes({a, b}, n, 21, &renderer))
  {
    multi.reset();
    const std::vector<PoseEstimate> e = multi.estimate(s.left, s.right, PixelOrder::BGR);
    for (int m = 0; m < 2; ++m)
    {
      found[m] += e[m].valid && close(e[m], s.poses[m]);
      excluded += e[m].excluded;
      EXPECT_FALSE(e[m].valid && !close(e[m], s.poses[m])) << "model " << m << " valid but wrong";
    }
    if (e[0].valid && e[1].valid)
    {
      // Apart in the images: no ball of one valid pose lies on the other's.
      for (int cam = 0; cam < 2; ++cam)
      {
        for (const Sphere& sa : a.spheres)
        {
          for (const Sphere& sb : b.spheres)
          {
            Eigen::Vector2d ua, ub;
            double ra, rb, unused;
            ASSERT_TRUE(
                renderer.rig().projectSphere(cam, e[0].search_pose.apply(sa.center), sa.radius, &ua, &ra, &unused));
            ASSERT_TRUE(
                renderer.rig().projectSphere(cam, e[1].search_pose.apply(sb.center), sb.radius, &ub, &rb, &unused));
            EXPECT_GT((ua - ub).norm(), 0.5 * (ra + rb));
          }
        }
      }
    }
  }
  EXPECT_GE(found[0], n - 1);
  EXPECT_GE(found[1], n - 1);
  std::cout << "shared colours: " << found[0] << ", " << found[1] << " of " << n << " found, " << excluded
            << " searched again without claimed balls" << std::endl;
}

TEST(MultiModel, AClaimedBallCannotSupportASecondModel)
{
  // Two copies of one model on a frame with one marker: the first valid pose claims its balls, and the second
  // model, searched again without them, finds nothing valid instead of the same marker.
  const ObjectModel a = defaultModel();
  ObjectModel twin = a;
  twin.frame_id = "twin";
  StereoRenderer renderer(a, RenderOptions());
  std::mt19937_64 rng(9);
  const Pose truth = renderer.randomPose(rng, 0.5, 1.0, 40.0);
  cv::Mat l, r;
  renderer.render(truth, SceneExtras(), 9, &l, &r);
  MultiPoseEstimator multi = makeMulti({a, twin}, renderer.rig(), unbudgeted());
  const std::vector<PoseEstimate> e = multi.estimate(l, r, PixelOrder::BGR);
  ASSERT_EQ(e.size(), 2u);
  const int winner = e[0].valid && !e[0].excluded ? 0 : 1;
  EXPECT_TRUE(e[winner].valid);
  EXPECT_TRUE(close(e[winner], truth));
  EXPECT_TRUE(e[1 - winner].excluded);
  EXPECT_FALSE(e[1 - winner].valid);
}

TEST(MultiModel, RefusesWhatCannotBeShared)
{
  const ObjectModel a = defaultModel(), b = ObjectModel::loadFile(sourcePath("config/model_tool.yaml"));
  StereoRenderer renderer(a, RenderOptions());
  ObjectModel c = b;  // one hue window more: nine classes
  c.colors[0].hue_lo_deg += 1.0f;
  c.colors.push_back(b.colors[0]);
  c.spheres[3].color = 4;
  expectError<ConfigError>([&] { makeMulti({a, c}, renderer.rig(), unbudgeted()); }, {"9 distinct colour classes"});
  EstimatorParams adapt = unbudgeted();
  adapt.colors.adapt = true;
  expectError<ConfigError>([&] { makeMulti({a, b}, renderer.rig(), adapt); }, {"colors.adapt", "single model"});
  expectError<ConfigError>([&] { MultiPoseEstimator(std::vector<std::unique_ptr<PoseEstimator>>{}); },
                           {"no object model"});
}

TEST(MultiModel, TrackingBothMarkersClassifiesTheirWindowsOnly)
{
  const ObjectModel a = defaultModel(), b = ObjectModel::loadFile(sourcePath("config/model_tool.yaml"));
  StereoRenderer renderer(a, RenderOptions());
  EstimatorParams p = unbudgeted();
  p.tracking.enabled = true;
  MultiPoseEstimator multi = makeMulti({a, b}, renderer.rig(), p);
  const std::vector<Scene> scenes = renderScenes({a, b}, 1, 31, &renderer);
  const Scene& s = scenes[0];
  const std::vector<PoseEstimate> cold = multi.estimate(s.left, s.right, PixelOrder::BGR);
  ASSERT_TRUE(cold[0].valid && cold[1].valid);
  EXPECT_EQ(cold[0].classified_fraction, 1.0);
  const std::vector<PoseEstimate> tracked = multi.estimate(s.left, s.right, PixelOrder::BGR);
  for (int m = 0; m < 2; ++m)
  {
    EXPECT_TRUE(tracked[m].tracked);
    EXPECT_TRUE(tracked[m].valid);
    EXPECT_TRUE(close(tracked[m], s.poses[m]));
    EXPECT_LT(tracked[m].classified_fraction, 0.8);
  }
}

}  // namespace stereo_ga_pose
