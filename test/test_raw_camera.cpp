// Raw (distorted, verged) cameras: the lens models against OpenCV, the evaluation pattern through its
// per-sphere quadratic against an exact reference, every CPU kernel against the reference, the rectified frame, and the
// calibration errors a real camera_info can carry.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "stereo_ga_pose/backends/cpu_fast.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/tracking_roi.h"
#include "stereo_ga_pose/render/accuracy.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
CameraCalibration camera(const std::string& model, std::vector<double> D)
{
  CameraCalibration c;
  c.width = 640;
  c.height = 480;
  c.K = {612, 0, 331.5, 0, 598, 232, 0, 0, 1};
  c.P = {612, 0, 331.5, 0, 0, 598, 232, 0, 0, 0, 1, 0};
  c.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  c.has_P = true;
  c.distortion_model = model;
  c.D = std::move(D);
  return c;
}

// OpenCV's projection of normalized points (x, y, 1) through K and D: the exact reference in double.
std::vector<cv::Point2d> opencvProject(const CameraCalibration& c, const std::vector<cv::Point3d>& pts)
{
  const cv::Mat K = (cv::Mat_<double>(3, 3) << c.K[0], c.K[1], c.K[2], c.K[3], c.K[4], c.K[5], c.K[6], c.K[7], c.K[8]);
  std::vector<cv::Point2d> out;
  if (c.distortion_model == "equidistant")
  {
    cv::fisheye::projectPoints(pts, out, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cv::Mat(c.D));
  }
  else
  {
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cv::Mat(c.D), out);
  }
  return out;
}

const std::vector<std::pair<std::string, std::vector<double>>>& lenses()
{
  static const std::vector<std::pair<std::string, std::vector<double>>> l = {
      {"plumb_bob", {-0.28, 0.09, 0.0008, -0.0005, -0.012}},
      {"rational_polynomial", {-0.31, 0.12, 0.0006, -0.0004, -0.02, 0.05, -0.03, 0.01}},
      {"equidistant", {-0.02, 0.004, -0.001, 0.0002}}};
  return l;
}
}  // namespace

TEST(RawCamera, LensModelsMatchOpenCV)
{
  for (const auto& [name, D] : lenses())
  {
    const CameraCalibration c = camera(name, D);
    const Distortion d = Distortion::fromCalibration(c, "test");
    std::vector<cv::Point3d> pts;
    for (double x = -0.6; x <= 0.6; x += 0.05)
    {
      for (double y = -0.45; y <= 0.45; y += 0.05)
      {
        pts.emplace_back(x, y, 1.0);
      }
    }
    const std::vector<cv::Point2d> want = opencvProject(c, pts);
    for (std::size_t i = 0; i < pts.size(); ++i)
    {
      const Eigen::Vector2d n = d.apply(Eigen::Vector2d(pts[i].x, pts[i].y));
      const double u = c.K[0] * n.x() + c.K[1] * n.y() + c.K[2], v = c.K[4] * n.y() + c.K[5];
      ASSERT_NEAR(u, want[i].x, 1e-6) << name << " point " << i;
      ASSERT_NEAR(v, want[i].y, 1e-6) << name << " point " << i;
      // The float path of the kernels: within 1e-3 px of the double one.
      const StereoRig rig = StereoRig::raw(c,
                                           [&]
                                           {
                                             CameraCalibration r = c;
                                             r.P[3] = -612 * 0.1;
                                             return r;
                                           }());
      float fu, fv;
      distortToPixel(rig.pointDistortion(0), static_cast<float>(pts[i].x), static_cast<float>(pts[i].y), &fu, &fv);
      ASSERT_NEAR(fu - 0.5, want[i].x, 2e-3) << name;
      ASSERT_NEAR(fv - 0.5, want[i].y, 2e-3) << name;
      Eigen::Vector2d back;
      ASSERT_TRUE(d.undistort(n, &back)) << name;
      ASSERT_NEAR((back - Eigen::Vector2d(pts[i].x, pts[i].y)).norm(), 0.0, 1e-9) << name;
    }
  }
}

// The bar: against a reference that distorts every evaluation point exactly (OpenCV, double), at
// most 1 % of the points may land on another pixel. The per-sphere quadratic (RawStencil) errs by up to 0.03 px,
// third order in the pattern's size: about 0.25 % of the points land on a neighbouring pixel.
TEST(RawCamera, EvaluationPointsLandOnTheExactPixel)
{
  const ObjectModel model = defaultModel();
  for (const auto& [name, D] : lenses())
  {
    RenderOptions o = RenderOptions::verged();
    const StereoRenderer r(model, o);
    CameraCalibration cams[2] = {r.left(), r.right()};
    for (auto& c : cams)
    {
      c.distortion_model = name;
      c.D = D;
    }
    const StereoRig rig = StereoRig::raw(cams[0], cams[1], &r.rig().extrinsics());
    const EvaluationSetup setup = EvaluationSetup::build(model, rig);
    LabelImage labels[2];
    for (auto& l : labels)
    {
      l.bits = cv::Mat::zeros(480, 640, CV_8UC1);
    }
    std::mt19937_64 rng(5);
    long total = 0, moved = 0;
    for (int n = 0; n < 60; ++n)
    {
      const Pose pose = r.randomPose(rng, 0.35, 1.2, 50.0, 0.5);
      std::vector<EvaluationPoint> pts;
      countPose(setup, labels, pose, &pts);
      const Eigen::Matrix3d R = pose.q.toRotationMatrix();
      for (const EvaluationPoint& ep : pts)
      {
        Eigen::Vector2d c;
        double rx, ry;
        ASSERT_TRUE(projectTerm(setup, R, pose, ep.sphere, ep.camera, &c, &rx, &ry));
        const auto& offsets = ep.inner ? setup.inner_offsets : setup.outer_offsets;
        const int k =
            static_cast<int>(&ep - &pts[0]) % static_cast<int>(setup.inner_offsets.size() + setup.outer_offsets.size());
        const Eigen::Vector2d o = offsets[ep.inner ? k : k - setup.inner_offsets.size()];
        const std::vector<cv::Point2d> px =
            opencvProject(cams[ep.camera], {cv::Point3d(c.x() + rx * o.x(), c.y() + ry * o.y(), 1.0)});
        const int u = static_cast<int>(std::floor(px[0].x + 0.5)), v = static_cast<int>(std::floor(px[0].y + 0.5));
        const bool in = u >= 0 && v >= 0 && u < 640 && v < 480;
        ++total;
        moved += in != ep.in_image || (in && (u != ep.u || v != ep.v));
      }
    }
    EXPECT_GT(total, 20000);
    EXPECT_LE(static_cast<double>(moved) / total, 0.01) << name << ": " << moved << " of " << total;
    std::printf("[   INFO   ] %s: %ld of %ld evaluation points on another pixel than the exact projection\n",
                name.c_str(), moved, total);
  }
}

TEST(RawCamera, EverySimdLevelMatchesTheReference)
{
  const ObjectModel model = defaultModel();
  const StereoRenderer r(model, RenderOptions::verged());
  std::mt19937_64 rng(3);
  int lens = 0;
  for (const auto& [name, D] : lenses())
  {
    if (testShort() && lens++ != 1)  // short mode: rational_polynomial here; the first mixed pair below has the others
    {
      continue;
    }
    CameraCalibration cams[2] = {r.left(), r.right()};
    for (auto& c : cams)
    {
      c.distortion_model = name;
      c.D = D;
    }
    const StereoRig rig = StereoRig::raw(cams[0], cams[1]);
    const EvaluationSetup es = EvaluationSetup::build(model, rig);
    const Pose truth = r.randomPose(rng, 0.4, 1.0, 45.0, 0.0);
    cv::Mat l, rr;
    r.render(truth, SceneExtras(), 2, &l, &rr);
    const LabelImage lab[2] = {classify(l, PixelOrder::BGR, model.colors), classify(rr, PixelOrder::BGR, model.colors)};
    const std::vector<Pose> poses = posesAround(truth, rng, {{150, 0.004}, {150, 0.05}, {100, 0.5}});
    expectEverySimdLevelMatches(es, lab, poses, name, 100);
  }
  // Two different lenses on one rig: the AVX-512 stencil carries both cameras in its lanes (a rational lens
  // beside a plumb_bob one divides by 1, a fisheye beside a polynomial one blends both models). Short mode
  // (emulated arm64, sanitizers): the first pair only.
  int pairs = 0;
  for (const auto& [left, right] : {std::make_pair(2, 0), std::make_pair(0, 1), std::make_pair(1, 2)})
  {
    if (testShort() && pairs++ > 0)
    {
      break;
    }
    CameraCalibration cams[2] = {r.left(), r.right()};
    cams[0].distortion_model = lenses()[left].first;
    cams[0].D = lenses()[left].second;
    cams[1].distortion_model = lenses()[right].first;
    cams[1].D = lenses()[right].second;
    const EvaluationSetup es = EvaluationSetup::build(model, StereoRig::raw(cams[0], cams[1]));
    const Pose truth = r.randomPose(rng, 0.4, 1.0, 45.0, 0.0);
    cv::Mat l, rr;
    r.render(truth, SceneExtras(), 2, &l, &rr);
    const LabelImage lab[2] = {classify(l, PixelOrder::BGR, model.colors), classify(rr, PixelOrder::BGR, model.colors)};
    const std::vector<Pose> poses = posesAround(truth, rng, {{150, 0.004}, {150, 0.05}, {100, 0.5}});
    expectEverySimdLevelMatches(es, lab, poses, cams[0].distortion_model + " | " + cams[1].distortion_model, 100);
  }
}

TEST(RawCamera, DeviceBackendsFallBackToTheCpuAndSayWhy)
{
  const ObjectModel model = defaultModel();
  const StereoRenderer r(model, RenderOptions::verged());
  EstimatorParams p;
  p.backend = "hls_csim";
  const auto est = makePoseEstimator(model, StereoRig::raw(r.left(), r.right()), p);
  EXPECT_EQ(est->backend().name(), "cpu");
  EXPECT_NE(est->backendReason().find("raw input"), std::string::npos) << est->backendReason();
}

TEST(RawCamera, ExtrinsicsFromTheStereoCalibrationAreTheTrueOnes)
{
  const StereoRenderer r(defaultModel(), RenderOptions::verged());
  const StereoRig from_info = StereoRig::raw(r.left(), r.right());
  EXPECT_LT((from_info.extrinsics().R - r.rig().extrinsics().R).norm(), 1e-9);
  EXPECT_LT((from_info.extrinsics().t - r.rig().extrinsics().t).norm(), 1e-9);
  // The rectified rig says the same through P and R.
  const StereoRig rect = r.rectifiedRig();
  EXPECT_LT((rect.extrinsics().R - r.rig().extrinsics().R).norm(), 1e-9);
  EXPECT_LT((rect.extrinsics().t - r.rig().extrinsics().t).norm(), 1e-9);
  EXPECT_NEAR(from_info.baseline(), 0.1, 1e-9);
}

TEST(RawCamera, TrackingRegionHoldsEveryPointOfNearbyPoses)
{
  const ObjectModel model = defaultModel();
  const StereoRenderer r(model, RenderOptions::verged());
  const EvaluationSetup setup = EvaluationSetup::build(model, r.rig());
  const EstimatorParams params;
  LabelImage labels[2];
  for (auto& l : labels)
  {
    l.bits = cv::Mat::zeros(480, 640, CV_8UC1);
  }
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int n = 0; n < 20; ++n)
  {
    const Pose last = r.randomPose(rng, 0.4, 1.2, 45.0, 1.0);
    const cv::Rect roi[2] = {trackingRegion(r.rig(), 0, model, params, last),
                             trackingRegion(r.rig(), 1, model, params, last)};
    if (last.t.z() > 0.7)
    {
      EXPECT_LT(roi[0].area(), 640 * 480 / 2) << "a tracked frame classifies only part of the image";
    }
    for (int k = 0; k < 30; ++k)
    {
      Pose p = last;
      const double w = params.tracking.position_window_m;
      p.t += Eigen::Vector3d(U(rng) * w, U(rng) * w, U(rng) * w);
      p.q =
          Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * U(rng), Eigen::Vector3d(U(rng), U(rng), 1).normalized())) * last.q;
      std::vector<EvaluationPoint> pts;
      countPose(setup, labels, p, &pts);
      for (const EvaluationPoint& ep : pts)
      {
        if (ep.in_image)
        {
          ASSERT_TRUE(roi[ep.camera].contains(cv::Point(ep.u, ep.v)))
              << "camera " << ep.camera << " point " << ep.u << "," << ep.v << " roi " << roi[ep.camera];
        }
      }
    }
  }
}

TEST(RawCamera, RectifiedPosesAreReportedInTheCameraFrame)
{
  CameraCalibration l = camera("plumb_bob", {}), r = camera("plumb_bob", {});
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int k = 0; k < 9; ++k)
  {
    l.R[k] = R(k / 3, k % 3);
  }
  r.P[3] = -612 * 0.1;
  const StereoRig rig(l, r);
  Pose rect;
  rect.t = Eigen::Vector3d(0.1, 0.0, 0.8);
  const Pose cam = rig.toCameraFrame(rect);
  EXPECT_LT((cam.t - R.transpose() * rect.t).norm(), 1e-12);
  EXPECT_LT((cam.q.toRotationMatrix() - R.transpose()).norm(), 1e-9);
}

// Accuracy on the verged rig, on the same poses as the ideal camera (AccuracyOptions draws them
// from the ideal pair): raw and rectified input both at least 95 % within 10 mm / 5 deg, the median within
// 1.2x of the ideal camera's.
TEST(RawCamera, VergedRigAccuracyRawAndRectified)
{
  const ObjectModel model = defaultModel();
  AccuracyOptions o;
  o.pairs = testShort() ? 6 : 40;
  o.seed = 7;
  const AccuracyReport ideal = measureAccuracy(model, unbudgeted(), o);
  o.render = RenderOptions::verged();
  for (const char* input : {"raw", "rectified"})
  {
    o.input = input;
    const AccuracyReport rep = measureAccuracy(model, unbudgeted(), o);
    std::printf("[   INFO   ] verged %s: success %.1f %%, median %.2f mm %.2f deg (ideal: %.1f %%, %.2f mm)\n", input,
                100 * rep.success_rate, 1000 * rep.median_translation_m, rep.median_rotation_deg,
                100 * ideal.success_rate, 1000 * ideal.median_translation_m);
    // Raw input through K and D is held within 1.2x the ideal camera. Rectified input carries stereo_image_proc's
    // bilinear resampling (spread about twice raw's): about 1.5x the ideal camera on these 40 poses, held at 1.6x.
    EXPECT_GE(rep.success_rate, testShort() ? 0.9 : 0.95) << input;
    EXPECT_LE(rep.median_translation_m, (o.input == "raw" ? 1.2 : 1.6) * ideal.median_translation_m) << input;
  }
}

TEST(RawCamera, CalibrationErrorsNameTheField)
{
  expectError<ConfigError>(
      [] {
        camera("fisheye624", {0.1, 0, 0, 0}).validate("left.yaml");
      },
      {"left.yaml", "unknown distortion_model 'fisheye624'"});
  expectError<ConfigError>(
      [] {
        camera("plumb_bob", {0.1, 0.2}).validate("left.yaml");
      },
      {"left.yaml", "distortion_coefficients (D)", "4 or 5", "got 2"});
  expectError<ConfigError>([] { camera("equidistant", {0.1, 0, 0, 0, 0}).validate("x"); }, {"4 (k1 k2 k3 k4)"});
  expectError<ConfigError>(
      []
      {
        CameraCalibration c = camera("plumb_bob", {});
        c.R = {1, 0, 0, 0, 2, 0, 0, 0, 1};
        c.validate("right.yaml");
      },
      {"right.yaml", "rectification_matrix (R) must be a rotation"});
  expectError<ConfigError>(
      []
      {
        CameraCalibration c = camera("plumb_bob", {});
        c.P[0] = 1224;  // a P from the 1280-wide calibration
        c.validate("left.yaml");
      },
      {"left.yaml", "projection_matrix (P) disagrees with camera_matrix (K)"});
  expectError<ConfigError>(
      []
      {
        CameraCalibration c = camera("plumb_bob", {});
        c.K[8] = 0;
        c.validateRaw("left.yaml");
      },
      {"left.yaml", "camera_matrix (K)"});
  const CameraCalibration c = camera("plumb_bob", {-0.2, 0.05, 0, 0, 0});
  RigExtrinsics zero;
  expectError<ConfigError>([&] { StereoRig::raw(c, c, &zero); }, {"baseline", "zero"});
  RigExtrinsics swapped;
  swapped.t = Eigen::Vector3d(0.1, 0, 0);  // the right camera at x = -0.1
  expectError<ConfigError>([&] { StereoRig::raw(c, c, &swapped); }, {"x = -0.1", "swapped"});
  expectError<ConfigError>([]
                           { RigExtrinsics::fromYamlString("rotation: [1, 0, 0]\ntranslation: [0, 0, 0]", "e.yaml"); },
                           {"e.yaml", "rotation"});
  expectError<ConfigError>(
      []
      {
        RigExtrinsics::fromYamlString("rotation: [1, 0, 0, 0, 1, 0, 0, 0, 1]\ntranslation: [-0.1, 0, 0]\nscale: 2",
                                      "e.yaml");
      },
      {"e.yaml", "unknown field 'scale'"});
  const RigExtrinsics ok = RigExtrinsics::fromYamlString("quaternion: [0, 0, 0, 1]\ntranslation: [-0.1, 0, 0]", "e");
  EXPECT_NEAR(StereoRig::raw(c, c, &ok).baseline(), 0.1, 1e-12);
}

// Through a lens, the pixel centroid of a sphere's silhouette (StereoRig::silhouetteCentre's polygon) against the
// centroid of the exact silhouette sampled every 1/20 px, for each lens model, in both cameras of the verged rig.
TEST(RawCamera, SilhouetteCentreMatchesTheExactSilhouette)
{
  const StereoRenderer r(defaultModel(), RenderOptions::verged());
  for (const auto& [name, D] : lenses())
  {
    CameraCalibration cams[2] = {r.left(), r.right()};
    for (auto& c : cams)
    {
      c.distortion_model = name;
      c.D = D;
    }
    const StereoRig rig = StereoRig::raw(cams[0], cams[1], &r.rig().extrinsics());
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.22, -0.15, 0.5), Eigen::Vector3d(-0.05, 0.1, 0.9)})
    {
      for (int cam = 0; cam < 2; ++cam)
      {
        Eigen::Vector2d got, uv;
        double rx, ry;
        ASSERT_TRUE(rig.silhouetteCentre(cam, p, 0.015, &got));
        ASSERT_TRUE(rig.projectSphere(cam, p, 0.015, &uv, &rx, &ry));
        const Eigen::Matrix3d R = cam == 0 ? Eigen::Matrix3d::Identity() : rig.extrinsics().R;
        const Eigen::Vector3d t = cam == 0 ? Eigen::Vector3d::Zero() : rig.extrinsics().t;
        const Eigen::Vector3d c = R * p + t;
        Eigen::Vector2d sum = Eigen::Vector2d::Zero();
        long n = 0;
        const double reach = 1.3 * std::max(rx, ry);
        for (double v = uv.y() - reach; v <= uv.y() + reach; v += 0.05)
        {
          for (double u = uv.x() - reach; u <= uv.x() + reach; u += 0.05)
          {
            Eigen::Vector2d ideal;
            ASSERT_TRUE(rig.normalizedFromPixel(cam, Eigen::Vector2d(u, v), &ideal));
            const Eigen::Vector3d d = Eigen::Vector3d(ideal.x(), ideal.y(), 1.0).normalized();
            if ((c - d.dot(c) * d).squaredNorm() <= 0.015 * 0.015)
            {
              sum += Eigen::Vector2d(u, v);
              ++n;
            }
          }
        }
        const Eigen::Vector2d want = sum / static_cast<double>(n);
        const double shift = (want - rig.project(cam, p)).norm(), miss = (got - want).norm();
        std::printf(
            "[   INFO   ] %s camera %d: the silhouette's centroid is %.4f px from the centre's projection, "
            "silhouetteCentre %.4f px from it\n",
            name.c_str(), cam, shift, miss);
        EXPECT_LT(miss, 0.002) << name << " camera " << cam;
      }
    }
  }
}
