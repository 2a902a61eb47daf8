#include "common.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "stereo_ga_pose/core/data_paths.h"

namespace stereo_ga_pose
{
namespace tools
{
nlohmann::json poseJson(const Pose& p)
{
  const Eigen::Quaterniond q = p.q.normalized();
  return {{"t_m", {p.t.x(), p.t.y(), p.t.z()}}, {"q_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

nlohmann::json estimateJson(int frame, const PoseEstimate& e)
{
  nlohmann::json j;
  j["frame"] = frame;
  j["ok"] = e.valid;
  const nlohmann::json p = poseJson(e.pose);
  j["t_m"] = p["t_m"];
  j["q_xyzw"] = p["q_xyzw"];
  j["fitness"] = e.fitness;
  j["generations"] = e.generations;
  j["attempts"] = e.attempts;
  j["seeds"] = e.seeds;                  // blob poses in the first population (search.blob_seeds)
  j["from_blobs"] = e.from_blobs;        // the pose is a refined blob pose the GA did not beat
  j["hue_shift_deg"] = e.hue_shift_deg;  // colors.adapt: the largest turn of a hue window from the model's
  j["stop"] = stopReasonName(e.stop);    // why the search ended; "budget": ga.max_frame_ms cut it short
  j["ms"] = e.timing.total_ms;
  // Row-major 6x6 as geometry_msgs/PoseWithCovariance: x, y, z (m) then rotations about the parent frame's fixed
  // X, Y, Z axes (rad). Only a valid estimate has one.
  if (e.valid)
  {
    std::vector<double> cov(36);
    for (int r = 0; r < 6; ++r)
    {
      for (int c = 0; c < 6; ++c)
      {
        cov[static_cast<std::size_t>(6 * r + c)] = e.covariance(r, c);
      }
    }
    j["cov"] = cov;
  }
  else
  {
    j["cov"] = nullptr;
  }
  return j;
}

cv::Mat readImage(const std::string& path, std::string* why)
{
  cv::Mat img;
  *why = "missing or not an image";
  try
  {
    img = cv::imread(path, cv::IMREAD_COLOR);
  }
  catch (const cv::Exception& e)
  {
    *why = "OpenCV refused it: " + e.err;  // e.err is one line; e.what() spans several
    img = cv::Mat();
  }
  return img;
}

std::string defaultModelPath() { return packageDataFile("config/model_4ball.yaml"); }

ObjectModel loadModelOrDefault(const std::string& path)
{
  return ObjectModel::loadFile(path.empty() ? defaultModelPath() : path);
}

void addSceneOptions(CLI::App& app, RenderOptions& ro)
{
  app.add_option("--distractors", ro.distractors, "same-hue discs on the background, per frame")->capture_default_str();
  app.add_option("--occluders", ro.occluders, "occluding boards hiding part of a sphere, per frame")
      ->capture_default_str();
  app.add_option("--noise", ro.noise_sigma, "pixel noise sigma (8-bit units)")->capture_default_str();
  app.add_option("--light", ro.light_level, "light level (1 = normal)")->capture_default_str();
  app.add_option_function<std::vector<double>>(
         "--cast", [&ro](const std::vector<double>& g) { std::copy(g.begin(), g.end(), ro.channel_gain.begin()); },
         "white balance: gains on red, green, blue (e.g. 1.15 1 0.8)")
      ->expected(3)
      ->check(CLI::Range(0.0, 4.0));
  app.add_option("--hidden-balls", ro.hidden_balls, "boxes hiding one ball in both views")->capture_default_str();
  app.add_option("--poles", ro.poles, "thin poles across two balls")->capture_default_str();
  app.add_option("--blur", ro.motion_blur_px, "horizontal motion blur, pixels")->capture_default_str();
  app.add_option("--shading", ro.shading, "the balls' diffuse shading (1: Lambertian; 0: flat, one colour each)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--specular", ro.specular, "glossy highlight on the balls (0: matte; 0.6: a shiny plastic)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--jpeg", ro.jpeg_quality, "JPEG quality each image goes through (0: none)")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
}

}  // namespace tools
}  // namespace stereo_ga_pose
