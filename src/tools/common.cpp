#include "common.h"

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

}  // namespace tools
}  // namespace stereo_ga_pose
