// Helpers shared by the command-line tools: one-line errors with exit status 2, the JSON form of an
// estimate, and the loading of the files every tool takes.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "stereo_ga_pose/core/pose_estimator.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

namespace CLI
{
class App;
}

namespace stereo_ga_pose
{
namespace tools
{
/// Exit status for a bad argument or file (the CLI contract).
constexpr int kBadInput = 2;

nlohmann::json poseJson(const Pose& p);
nlohmann::json estimateJson(int frame, const PoseEstimate& e);

/// A colour image (BGR), or an empty Mat with `why` set to one line: missing or not an image, or what OpenCV
/// refused (a header claiming more than CV_IO_MAX_IMAGE_PIXELS pixels throws).
cv::Mat readImage(const std::string& path, std::string* why);

/// The model at `path`, or the package's config/model_4ball.yaml when `path` is empty.
ObjectModel loadModelOrDefault(const std::string& path);
std::string defaultModelPath();

/// The rendered scene's conditions that `render` and `accuracy` both take (--distractors, --occluders, --noise,
/// --light, --cast, --hidden-balls, --poles, --blur, --shading, --specular, --jpeg), bound to `ro`: one list, so
/// that a condition the renderer gains reaches both tools.
void addSceneOptions(CLI::App& app, RenderOptions& ro);

}  // namespace tools
}  // namespace stereo_ga_pose
