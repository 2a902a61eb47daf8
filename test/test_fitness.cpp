#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/backends/thread_pool.h"
#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/fitness_backend.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
struct Fixture : ::testing::Test
{
  ObjectModel model = defaultModel();
  StereoRenderer renderer{model, RenderOptions()};
  EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
  Pose pose;
  LabelImage labels[2];

  Fixture()
  {
    pose.t = Eigen::Vector3d(0.02, -0.01, 0.7);
    for (auto& l : labels)
    {
      l.bits = cv::Mat::zeros(480, 640, CV_8UC1);
    }
  }

  // Paints the projected disc (scale * radius) of sphere s in camera cam with that sphere's colour bit.
  void paintDisc(int cam, std::size_t s, double scale_lo, double scale_hi)
  {
    Eigen::Vector2d uv;
    double rx, ry;
    ASSERT_TRUE(
        setup.rig.projectSphere(cam, pose.apply(model.spheres[s].center), model.spheres[s].radius, &uv, &rx, &ry));
    cv::Mat& img = labels[cam].bits;
    for (int v = 0; v < img.rows; ++v)
    {
      for (int u = 0; u < img.cols; ++u)
      {
        const double d = std::hypot((u - uv.x()) / rx, (v - uv.y()) / ry);
        if (d >= scale_lo && d <= scale_hi)
        {
          img.at<std::uint8_t>(v, u) |= setup.spheres[s].color_bit;
        }
      }
    }
  }

  StereoCounts counts() const { return countPose(setup, labels, pose); }
};
using Fitness = Fixture;
}  // namespace

TEST_F(Fitness, PatternRadiiAreDocumented)
{
  ASSERT_EQ(setup.inner_offsets.size(), 24u);
  ASSERT_EQ(setup.outer_offsets.size(), 24u);
  EXPECT_NEAR(setup.inner_offsets[0].norm(), 0.45, 1e-12);
  EXPECT_NEAR(setup.inner_offsets[1].norm(), 0.8, 1e-12);
  EXPECT_NEAR(setup.outer_offsets[0].norm(), 1.25, 1e-12);
  EXPECT_NEAR(setup.outer_offsets[1].norm(), 1.7, 1e-12);
}

TEST_F(Fitness, EmptyLabelsScoreZero)
{
  const StereoCounts c = counts();
  for (const auto& cc : c.cam)
  {
    EXPECT_EQ(cc.inner_hits, 0);
    EXPECT_EQ(cc.outer_hits, 0);
    EXPECT_EQ(cc.points, 192);
  }
  EXPECT_DOUBLE_EQ(fitnessFromCounts(c), 0.0);
}

TEST_F(Fitness, OneDiscInOneCamera)
{
  paintDisc(0, 0, 0.0, 1.0);  // the red ball, left only
  const StereoCounts c = counts();
  EXPECT_EQ(c.cam[0].inner_hits, 24);
  EXPECT_EQ(c.cam[0].outer_hits, 0);
  EXPECT_EQ(c.cam[1].inner_hits, 0);
  EXPECT_DOUBLE_EQ(fitnessFromCounts(c), 0.5 * 24.0 / 192.0);
}

TEST_F(Fitness, PerfectMatchIsHalf)
{
  for (int cam = 0; cam < 2; ++cam)
  {
    for (std::size_t s = 0; s < 4; ++s)
    {
      paintDisc(cam, s, 0.0, 1.0);
    }
  }
  const StereoCounts c = counts();
  EXPECT_EQ(c.cam[0].inner_hits, 96);
  EXPECT_EQ(c.cam[1].inner_hits, 96);
  EXPECT_EQ(c.cam[0].outer_hits, 0);
  EXPECT_DOUBLE_EQ(fitnessFromCounts(c), 0.5);  // (96 - 0) / 192 per camera, averaged (Eq. 3)
}

TEST_F(Fitness, ColourInTheRingIsPenalized)
{
  paintDisc(1, 2, 1.1, 2.0);  // blue around the blue ball in the right image
  const StereoCounts c = counts();
  EXPECT_EQ(c.cam[1].inner_hits, 0);
  EXPECT_EQ(c.cam[1].outer_hits, 24);
  EXPECT_DOUBLE_EQ(fitnessFromCounts(c), 0.5 * -24.0 / 192.0);
}

// A ball merged with background of its colour: its ring is its colour, which the paper's fitness counts against
// it. Left out for that ball only, the ring neither counts for nor against; another ball's ring still does.
TEST_F(Fitness, RingsOfMergedBallsCanBeLeftOut)
{
  for (int cam = 0; cam < 2; ++cam)
  {
    paintDisc(cam, 0, 0.0, 2.0);  // the red ball merged with red all round it
    paintDisc(cam, 1, 0.0, 1.0);
    paintDisc(cam, 2, 1.1, 2.0);  // blue round the blue ball, which is missing
  }
  const double paper = fitnessFromCounts(counts());
  EXPECT_DOUBLE_EQ(paper, (48.0 - 48.0) / 192.0);
  EXPECT_DOUBLE_EQ(fitnessWithoutRings(setup, labels, pose, {}), paper);
  EXPECT_DOUBLE_EQ(fitnessWithoutRings(setup, labels, pose, {0}), (48.0 - 24.0) / 192.0);
  EXPECT_DOUBLE_EQ(fitnessWithoutRings(setup, labels, pose, {0, 2}), 48.0 / 192.0);
}

TEST_F(Fitness, OtherColoursDoNotCount)
{
  labels[0].bits.setTo(cv::Scalar(0xF0));  // bits of colours the model does not have
  const StereoCounts c = counts();
  EXPECT_EQ(c.cam[0].inner_hits, 0);
  EXPECT_EQ(c.cam[0].outer_hits, 0);
}

TEST_F(Fitness, FullImageOfAColourCancels)
{
  labels[0].bits.setTo(cv::Scalar(0x01));  // red everywhere
  const StereoCounts c = counts();
  EXPECT_EQ(c.cam[0].inner_hits, 24);
  EXPECT_EQ(c.cam[0].outer_hits, 24);
  EXPECT_DOUBLE_EQ(cameraFitness(c.cam[0]), 0.0);
}

TEST_F(Fitness, PointsOutsideTheImageScoreZero)
{
  labels[0].bits.setTo(cv::Scalar(0x0F));
  labels[1].bits.setTo(cv::Scalar(0x0F));
  pose.t = Eigen::Vector3d(-0.52, 0.0, 1.0);  // left edge: the red ball is in view, the others are not
  std::vector<EvaluationPoint> pts;
  const StereoCounts c = countPose(setup, labels, pose, &pts);
  int outside = 0, hits = 0;
  for (const auto& p : pts)
  {
    outside += p.camera == 0 && !p.in_image;
    hits += p.camera == 0 && p.hit;
    EXPECT_TRUE(!p.hit || p.in_image);
  }
  EXPECT_GT(outside, 0);
  EXPECT_EQ(hits, c.cam[0].inner_hits + c.cam[0].outer_hits);
  EXPECT_EQ(c.cam[0].points, 192);
  EXPECT_EQ(c.cam[0].inner_hits + c.cam[0].outer_hits + outside, 192);
  pose.t = Eigen::Vector3d(0.0, 0.0, -1.0);  // behind the camera
  EXPECT_EQ(countPose(setup, labels, pose).cam[0].inner_hits, 0);
}

TEST_F(Fitness, BackendsMatchTheReferenceOnRenderedFrames)
{
  std::mt19937_64 rng(5);
  for (int frame = 0; frame < 4; ++frame)
  {
    RenderOptions ro;
    ro.distractors = frame;  // same-hue clutter too
    StereoRenderer r(model, ro);
    const Pose truth = r.randomPose(rng, 0.5, 1.0, 45.0);
    cv::Mat l, rr;
    r.render(truth, r.randomExtras(truth, rng), frame, &l, &rr);
    const LabelImage lab[2] = {classify(l, PixelOrder::BGR, model.colors), classify(rr, PixelOrder::BGR, model.colors)};
    const std::vector<Pose> poses = posesAround(truth, rng, {{100, 0.005}, {100, 0.05}, {100, 0.6}});
    // Every backend this build runs without a device, against the reference (cpu_reference is countPose
    // itself, so comparing it would prove nothing).
    for (const std::string& name : hostBackends())
    {
      if (name == "cpu_reference")
      {
        continue;
      }
      auto backend = makeBackend(namedBackend(name));
      backend->configure(setup);
      backend->upload(lab[0], lab[1]);
      std::vector<StereoCounts> got;
      backend->evaluate(poses, got);
      ASSERT_EQ(got.size(), poses.size());
      int nonzero = 0;
      for (std::size_t i = 0; i < poses.size(); ++i)
      {
        const StereoCounts want = countPose(setup, lab, poses[i]);
        ASSERT_EQ(got[i], want) << name << " frame " << frame << " pose " << i;
        nonzero += want.cam[0].inner_hits > 0;
      }
      EXPECT_GT(nonzero, 50) << "the comparison must cover poses that score";
    }
  }
}

// Every point loop of the fast backend this CPU can run, on patterns that fill no whole SIMD step (10 + 7
// points, a five-sphere model: one full group of four and one short group) and a long one (40 + 40), against
// the reference.
TEST_F(Fitness, EverySimdLevelMatchesTheReference)
{
  ObjectModel odd = model;
  odd.sampling.inner_points = 10;
  odd.sampling.outer_points = 7;
  odd.spheres.push_back(odd.spheres[0]);
  odd.spheres.back().center = Eigen::Vector3d(0.02, 0.03, 0.04);
  ObjectModel dense = model;  // more than 64 points: the AVX-512 loop with offsets read from memory
  dense.sampling.inner_points = dense.sampling.outer_points = 40;
  std::mt19937_64 rng(9);
  StereoRenderer r(model, RenderOptions());
  for (const ObjectModel* m : {&model, &odd, &dense})
  {
    const EvaluationSetup es = EvaluationSetup::build(*m, r.rig());
    const Pose truth = r.randomPose(rng, 0.5, 1.0, 45.0);
    cv::Mat l, rr;
    r.render(truth, r.randomExtras(truth, rng), 2, &l, &rr);
    const LabelImage lab[2] = {classify(l, PixelOrder::BGR, model.colors), classify(rr, PixelOrder::BGR, model.colors)};
    const std::vector<Pose> poses = posesAround(truth, rng, {{150, 0.004}, {150, 0.05}, {100, 0.5}});
    expectEverySimdLevelMatches(es, lab, poses, "spheres " + std::to_string(m->spheres.size()), 100);
  }
}

// Spheres straddling the image corners, on labels set everywhere: the border path of every kernel, down to
// the image's last bytes, against the reference.
TEST_F(Fitness, EverySimdLevelMatchesTheReferenceAtTheCorners)
{
  LabelImage full[2];
  for (int c = 0; c < 2; ++c)
  {
    full[c].bits = cv::Mat(480, 640, CV_8UC1, cv::Scalar(0xFF));
    full[c].bits.at<std::uint8_t>(479, 639) = 0x01;  // the very last byte differs
  }
  const CameraCalibration& cam = setup.rig.camera(0);
  std::vector<Pose> poses;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> jitter(-25.0, 25.0), depth(0.5, 1.0);
  for (int i = 0; i < 400; ++i)
  {
    const double u = (i % 4 < 2 ? 0.0 : 639.0) + jitter(rng), v = (i % 2 ? 0.0 : 479.0) + jitter(rng);
    const double z = depth(rng);
    Pose p;
    p.t = Eigen::Vector3d((u - cam.cx()) / cam.fx() * z, (v - cam.cy()) / cam.fy() * z, z) - model.spheres[0].center;
    poses.push_back(p);
  }
  for (SimdLevel k : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512, SimdLevel::kNeon})
  {
    CpuFastBackend be(1, k);
    be.configure(setup);
    be.upload(full[0], full[1]);
    std::vector<StereoCounts> got;
    be.evaluate(poses, got);
    for (std::size_t i = 0; i < poses.size(); ++i)
    {
      ASSERT_EQ(got[i], countPose(setup, full, poses[i])) << simdLevelName(be.kernel()) << " pose " << i;
    }
    be.configure(setup);  // configured again after the upload: the labels stay, and so do the counts
    std::vector<StereoCounts> again;
    be.evaluate(poses, again);
    EXPECT_EQ(again, got) << simdLevelName(be.kernel());
  }
}

TEST_F(Fitness, ThreadedFastBackendMatchesSingleThreaded)
{
  labels[0].bits.setTo(cv::Scalar(0x05));
  labels[1].bits.setTo(cv::Scalar(0x0A));
  paintDisc(0, 1, 0.0, 1.0);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<Pose> poses;
  for (int i = 0; i < 3000; ++i)
  {
    Pose p = pose;
    p.t += 0.05 * Eigen::Vector3d(N(rng), N(rng), N(rng));
    poses.push_back(p);
  }
  CpuFastBackend one(1), many(4);
  std::vector<StereoCounts> a, b;
  for (CpuFastBackend* be : {&one, &many})
  {
    be->configure(setup);
    be->upload(labels[0], labels[1]);
  }
  one.evaluate(poses, a);
  many.evaluate(poses, b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    ASSERT_EQ(a[i], b[i]) << i;
  }
}

TEST(ThreadPool, CoversTheRangeOnce)
{
  ThreadPool pool(3);
  for (std::size_t n : {1u, 2u, 5u, 100u, 1001u})
  {
    std::vector<std::atomic<int>> hits(n);
    pool.parallelFor(n,
                     [&](std::size_t b, std::size_t e)
                     {
                       for (std::size_t i = b; i < e; ++i)
                       {
                         ++hits[i];
                       }
                     });
    for (std::size_t i = 0; i < n; ++i)
    {
      ASSERT_EQ(hits[i].load(), 1) << n << " " << i;
    }
  }
}

TEST(Backends, UnknownNameListsKnownOnes)
{
  expectError<ConfigError>([] { makeBackend(namedBackend("fpga9000")); }, {"fpga9000", "cpu"});
}
