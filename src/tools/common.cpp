#include "common.h"

#include <fstream>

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
  j["ms"] = e.timing.total_ms;
  return j;
}

std::string defaultModelPath() { return packageDataFile("config/model_4ball.yaml"); }

ObjectModel loadModelOrDefault(const std::string& path)
{
  return ObjectModel::loadFile(path.empty() ? defaultModelPath() : path);
}

}  // namespace tools
}  // namespace stereo_ga_pose
