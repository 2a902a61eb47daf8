// The estimator on images the package's renderer did not make: flat discs drawn with OpenCV primitives over a
// textured background, for a rig written by hand (a calibration YAML), so a shared mistake of the renderer
// and the estimator cannot hide.
#include <gtest/gtest.h>

#include <numeric>
#include <opencv2/imgproc.hpp>
#include <random>

#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/pose_estimator.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
CameraCalibration camera(double tx)
{
  // fx = fy = 580, off-centre principal point, right camera 0.12 m to the right.
  const double f = 580.0, cx = 331.5, cy = 237.25;
  return CameraCalibration::fromYamlString(
      "image_width: 640\nimage_height: 480\ncamera_name: hand\n"
      "camera_matrix: {rows: 3, cols: 3, data: [580, 0, 331.5, 0, 580, 237.25, 0, 0, 1]}\n"
      "distortion_model: plumb_bob\ndistortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n"
      "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
      "projection_matrix: {rows: 3, cols: 4, data: [" +
          std::to_string(f) + ", 0, " + std::to_string(cx) + ", " + std::to_string(-f * tx) + ", 0, " +
          std::to_string(f) + ", " + std::to_string(cy) + ", 0, 0, 0, 1, 0]}\n",
      "hand-written calibration");
}

// A ball drawn as the filled disc of its projected outline (the silhouette of a sphere is an ellipse whose
// centre lies off the projected centre by (R/Z)^2: below 0.1 px here), in its colour's hue.
void drawBall(cv::Mat& img, const CameraCalibration& c, double tx, const Eigen::Vector3d& p, double radius,
              double hue_deg)
{
  const double u = c.fx() * (p.x() - tx) / p.z() + c.cx(), v = c.fy() * p.y() / p.z() + c.cy();
  const double r = c.fx() * radius / std::sqrt(p.squaredNorm() - radius * radius);
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue_deg / 2.0, 220, 230)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b col = bgr.at<cv::Vec3b>(0, 0);
  constexpr int kShift = 4;  // sub-pixel centre and radius
  cv::circle(img, cv::Point(static_cast<int>(std::lround(u * 16)), static_cast<int>(std::lround(v * 16))),
             static_cast<int>(std::lround(r * 16)), cv::Scalar(col[0], col[1], col[2]), cv::FILLED, cv::LINE_AA,
             kShift);
}

cv::Mat background(std::mt19937_64& rng)
{
  cv::Mat grey(480, 640, CV_8UC1), img;
  cv::randu(grey, cv::Scalar(60), cv::Scalar(140));  // grey noise: no hue survives the saturation gate
  cv::cvtColor(grey, img, cv::COLOR_GRAY2BGR);
  std::uniform_int_distribution<int> x(0, 639), y(0, 479);
  for (int i = 0; i < 25; ++i)  // dark grey boxes and lines as clutter
  {
    cv::rectangle(img, cv::Rect(x(rng), y(rng), 40, 25), cv::Scalar(40, 45, 50), cv::FILLED);
    cv::line(img, cv::Point(x(rng), y(rng)), cv::Point(x(rng), y(rng)), cv::Scalar(200, 200, 200), 2);
  }
  return img;
}
}  // namespace

TEST(Primitives, DiscsDrawnWithOpenCvGiveThePose)
{
  const ObjectModel model = defaultModel();
  const double baseline = 0.12;
  const StereoRig rig(camera(0.0), camera(baseline));
  EstimatorParams params = unbudgeted();
  const auto est = makePoseEstimator(model, rig, params);
  std::mt19937_64 rng(3);
  int within = 0;
  const int pairs = 6;
  for (int i = 0; i < pairs; ++i)
  {
    Pose truth;
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    truth.t = Eigen::Vector3d(0.08 * U(rng), 0.06 * U(rng), 0.6 + 0.2 * U(rng));
    truth.q = Eigen::AngleAxisd(0.5 * U(rng), Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized()) *
              Eigen::Quaterniond::Identity();
    cv::Mat img[2] = {background(rng), background(rng)};
    std::vector<std::size_t> order(model.spheres.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),  // far to near: a nearer ball covers a farther one
              [&](std::size_t a, std::size_t b)
              { return truth.apply(model.spheres[a].center).z() > truth.apply(model.spheres[b].center).z(); });
    for (int cam = 0; cam < 2; ++cam)
    {
      for (std::size_t k : order)
      {
        const auto& s = model.spheres[k];
        drawBall(img[cam], rig.camera(cam), cam == 0 ? 0.0 : baseline, truth.apply(s.center), s.radius,
                 model.colors[s.color].hueCentreDeg());
      }
    }
    est->reset();
    const PoseEstimate e = est->estimate(img[0], img[1], PixelOrder::BGR);
    const double err_mm = 1000.0 * (e.pose.t - truth.t).norm();
    const double err_deg = rotationDistance(e.pose.q, truth.q) * 180.0 / M_PI;
    EXPECT_TRUE(e.valid) << "pair " << i << " fitness " << e.fitness;
    within += e.valid && err_mm < 3.0 && err_deg < 2.0;
    EXPECT_LT(err_mm, 3.0) << "pair " << i;
  }
  EXPECT_EQ(within, pairs);
}
