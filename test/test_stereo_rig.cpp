#include <gtest/gtest.h>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/estimator_params.h"
#include "stereo_ga_pose/core/stereo_rig.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
std::string calib(const std::string& p = "[600, 0, 319.5, -60, 0, 600, 239.5, 0, 0, 0, 1, 0]")
{
  return "image_width: 640\nimage_height: 480\ncamera_name: right\n"
         "camera_matrix: {rows: 3, cols: 3, data: [600, 0, 319.5, 0, 600, 239.5, 0, 0, 1]}\n"
         "distortion_model: plumb_bob\ndistortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n"
         "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n" +
         (p.empty() ? std::string() : "projection_matrix: {rows: 3, cols: 4, data: " + p + "}\n");
}

StereoRig rig()
{
  return StereoRig(CameraCalibration::fromYamlString(calib("[600, 0, 319.5, 0, 0, 600, 239.5, 0, 0, 0, 1, 0]")),
                   CameraCalibration::fromYamlString(calib()));
}
}  // namespace

TEST(StereoRig, ProjectsByHand)
{
  const StereoRig r = rig();
  EXPECT_NEAR(r.baseline(), 0.1, 1e-12);
  EXPECT_TRUE(r.centre(1).isApprox(Eigen::Vector3d(0.1, 0, 0)));
  double depth = 0;
  const Eigen::Vector2d l = r.project(0, Eigen::Vector3d(0.1, -0.05, 1.0), &depth);
  EXPECT_DOUBLE_EQ(l.x(), 379.5);  // 600 * 0.1 / 1 + 319.5
  EXPECT_DOUBLE_EQ(l.y(), 209.5);  // 600 * -0.05 + 239.5
  EXPECT_DOUBLE_EQ(depth, 1.0);
  const Eigen::Vector2d rr = r.project(1, Eigen::Vector3d(0.1, -0.05, 1.0));
  EXPECT_DOUBLE_EQ(rr.x(), 319.5);  // (60 - 60) / 1 + 319.5: disparity f * B / z = 60 px
  EXPECT_DOUBLE_EQ(rr.y(), 209.5);
  const Eigen::Vector2d far = r.project(0, Eigen::Vector3d(-0.4, 0.2, 2.0));
  EXPECT_DOUBLE_EQ(far.x(), 199.5);
  EXPECT_DOUBLE_EQ(far.y(), 299.5);
}

TEST(StereoRig, SphereRadiusFromAngularSize)
{
  const StereoRig r = rig();
  Eigen::Vector2d uv;
  double rx, ry;
  ASSERT_TRUE(r.projectSphere(0, Eigen::Vector3d(0, 0, 1.0), 0.015, &uv, &rx, &ry));
  EXPECT_NEAR(rx, 600 * 0.015 / std::sqrt(1.0 - 0.015 * 0.015), 1e-12);  // 9.00101 px
  EXPECT_DOUBLE_EQ(rx, ry);
  EXPECT_DOUBLE_EQ(uv.x(), 319.5);
  // The right camera sees the same sphere from 0.1 m aside: farther, so slightly smaller.
  ASSERT_TRUE(r.projectSphere(1, Eigen::Vector3d(0, 0, 1.0), 0.015, &uv, &rx, &ry));
  EXPECT_NEAR(rx, 600 * 0.015 / std::sqrt(1.01 - 0.015 * 0.015), 1e-12);
  EXPECT_DOUBLE_EQ(uv.x(), 259.5);
  EXPECT_FALSE(r.projectSphere(0, Eigen::Vector3d(0, 0, -1.0), 0.015, &uv, &rx, &ry)) << "behind the camera";
  EXPECT_FALSE(r.projectSphere(0, Eigen::Vector3d(0, 0, 0.01), 0.015, &uv, &rx, &ry)) << "camera inside";
}

TEST(StereoRig, TriangulationInvertsProjection)
{
  const StereoRig r = rig();
  const Eigen::Vector3d p(0.12, -0.07, 0.83);
  const Eigen::Vector3d q = r.triangulate(r.project(0, p), r.project(1, p));
  EXPECT_LT((p - q).norm(), 1e-9);
}

TEST(CameraCalibration, RoundTripsThroughYaml)
{
  const CameraCalibration c = CameraCalibration::fromYamlString(calib());
  const CameraCalibration d = CameraCalibration::fromYamlString(c.toYamlString());
  EXPECT_EQ(d.width, 640);
  EXPECT_EQ(d.P, c.P);
  EXPECT_EQ(d.K, c.K);
}

TEST(CameraCalibration, ErrorsNameTheField)
{
  expectError<ConfigError>([] { CameraCalibration::fromYamlString(calib(""), "right.yaml"); },
                           {"right.yaml", "projection_matrix"});
  expectError<ConfigError>(
      [] { CameraCalibration::fromYamlString(calib("[0, 0, 319.5, -60, 0, 600, 239.5, 0, 0, 0, 1, 0]"), "r.yaml"); },
      {"r.yaml", "fx and fy must be positive"});
  expectError<ConfigError>(
      [] { CameraCalibration::fromYamlString(calib("[-600, 0, 319.5, -60, 0, 600, 239.5, 0, 0, 0, 1, 0]"), "r.yaml"); },
      {"fx"});
  expectError<ConfigError>(
      [] { CameraCalibration::fromYamlString(calib("[.nan, 0, 319.5, -60, 0, 600, 239.5, 0, 0, 0, 1, 0]"), "r.yaml"); },
      {"r.yaml", "projection_matrix.data[0]", "finite"});
  expectError<ConfigError>(
      [] { CameraCalibration::fromYamlString(calib("[600, 0, 319.5, -60, 0, 600, 239.5, 0]"), "r.yaml"); },
      {"projection_matrix.data", "12 numbers"});
  expectError<ConfigError>([] { CameraCalibration::fromYamlString("image_width: 640\n", "r.yaml"); },
                           {"r.yaml", "image_height"});
  expectError<ConfigError>([] { CameraCalibration::loadYamlFile("/nonexistent/left.yaml"); },
                           {"/nonexistent/left.yaml"});
}

TEST(CameraCalibration, InputStringsAreQuotedClipped)
{
  // A megabyte field is quoted as its first 64 characters and its length, not whole.
  CameraCalibration c = CameraCalibration::fromYamlString(calib());
  c.distortion_model = std::string(1000000, 'x');
  try
  {
    c.validate("left.yaml");
    ADD_FAILURE() << "a 1 MB distortion_model was accepted";
  }
  catch (const ConfigError& e)
  {
    const std::string m = e.what();
    EXPECT_LT(m.size(), 300u);
    EXPECT_NE(m.find("distortion_model 'xxxx"), std::string::npos) << m;
    EXPECT_NE(m.find("...[1000000 chars]"), std::string::npos) << m;
  }
  EXPECT_EQ(clipped("short"), "short");
  EXPECT_EQ(clipped(std::string(65, 'a')), std::string(64, 'a') + "...[65 chars]");
  try
  {
    EstimatorParams::fromYamlString("preset: " + std::string(100000, 'b') + "\n", "p.yaml");
    ADD_FAILURE() << "a 100 kB preset name was accepted";
  }
  catch (const ConfigError& e)
  {
    EXPECT_LT(std::string(e.what()).size(), 400u) << std::string(e.what()).substr(0, 400);
  }
}

TEST(StereoRig, RejectsAPairWithoutBaseline)
{
  const CameraCalibration left =
      CameraCalibration::fromYamlString(calib("[600, 0, 319.5, 0, 0, 600, 239.5, 0, 0, 0, 1, 0]"));
  expectError<ConfigError>([&] { StereoRig(left, left); }, {"right camera", "baseline"});
}

TEST(Calibration, OutOfRangeValuesAreRefusedNamingTheFile)
{
  const auto yaml = [](const std::string& size, const std::string& p)
  {
    return "image_width: " + size +
           "\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [600, 0, 320, 0, 600, "
           "240, 0, 0, 1]}\nprojection_matrix: {rows: 3, cols: 4, data: [" +
           p + "]}\n";
  };
  const std::string ok_p = "600, 0, 320, 0, 0, 600, 240, 0, 0, 0, 1, 0";
  EXPECT_NO_THROW(CameraCalibration::fromYamlString(yaml("640", ok_p), "cal.yaml"));
  expectError<ConfigError>([&] { CameraCalibration::fromYamlString(yaml("1000000", ok_p), "cal.yaml"); },
                           {"cal.yaml", "image_width"});
  expectError<ConfigError>(
      [&]
      { CameraCalibration::fromYamlString(yaml("640", "1e300, 0, 320, 0, 0, 600, 240, 0, 0, 0, 1, 0"), "cal.yaml"); },
      {"cal.yaml", "out of range"});
  expectError<ConfigError>(
      [&]
      { CameraCalibration::fromYamlString(yaml("640", "600, 0, 1e12, 0, 0, 600, 240, 0, 0, 0, 1, 0"), "cal.yaml"); },
      {"cal.yaml", "out of range"});
  expectError<ConfigError>(
      [&]
      {
        StereoRig(
            CameraCalibration::fromYamlString(yaml("640", ok_p), "l.yaml"),
            CameraCalibration::fromYamlString(yaml("640", "600, 0, 320, 60, 0, 600, 240, 0, 0, 0, 1, 0"), "r.yaml"));
      },
      {"right camera", "LEFT"});
}

namespace
{
// The centroid of a sphere's image by brute force: samples every 1/20 px over its window, keeps those whose
// ray (`ray(uv)`, camera frame) meets the sphere at `c` (camera frame), and averages them.
template <typename Ray>
Eigen::Vector2d bruteForceCentroid(const Eigen::Vector2d& around, double reach, const Eigen::Vector3d& c, double radius,
                                   Ray ray)
{
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  long n = 0;
  for (double v = around.y() - reach; v <= around.y() + reach; v += 0.05)
  {
    for (double u = around.x() - reach; u <= around.x() + reach; u += 0.05)
    {
      const Eigen::Vector3d d = ray(Eigen::Vector2d(u, v)).normalized();
      const double along = d.dot(c);
      if (along > 0 && (c - along * d).squaredNorm() <= radius * radius)
      {
        sum += Eigen::Vector2d(u, v);
        ++n;
      }
    }
  }
  return sum / static_cast<double>(n);
}
}  // namespace

// A sphere's image is an ellipse whose centre is pushed away from the principal point; the closed form
// c_xy c_z / (c_z^2 - R^2) against the centroid of the exact silhouette, in both cameras of a rectified pair.
TEST(StereoRig, SilhouetteCentreIsTheConicsCentre)
{
  const StereoRig r = rig();
  const double radius = 0.015;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.25, -0.18, 0.55), Eigen::Vector3d(-0.1, 0.05, 0.8)})
  {
    for (int cam = 0; cam < 2; ++cam)
    {
      Eigen::Vector2d conic;
      ASSERT_TRUE(r.silhouetteCentre(cam, p, radius, &conic));
      const Eigen::Vector2d centre = r.project(cam, p);
      const Eigen::Vector3d c = p - r.centre(cam);
      const Eigen::Vector2d want = bruteForceCentroid(
          centre, 600 * radius / c.z() * 1.3, c, radius,
          [&](const Eigen::Vector2d& uv)
          { return Eigen::Vector3d((uv.x() - r.cx(cam)) / r.fx(cam), (uv.y() - r.cy(cam)) / r.fy(cam), 1.0); });
      EXPECT_NEAR((conic - want).norm(), 0.0, 0.004) << "camera " << cam;
      // The shift itself: about x (R / z)^2 in the normalized plane, here 0.03-0.25 px, away from the centre.
      EXPECT_GT((want - centre).norm(), 0.02) << "camera " << cam;
      EXPECT_GT((want - centre).dot(centre - Eigen::Vector2d(r.cx(cam), r.cy(cam))), 0.0) << "camera " << cam;
    }
  }
}
