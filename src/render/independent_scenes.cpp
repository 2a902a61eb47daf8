#include "stereo_ga_pose/render/independent_scenes.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "stereo_ga_pose/core/camera_calibration.h"

namespace stereo_ga_pose
{
SceneSet loadSceneSet(const std::string& dir)
{
  SceneSet s;
  s.dir = dir;
  s.rig = StereoRig(CameraCalibration::loadYamlFile(dir + "/left.yaml"),
                    CameraCalibration::loadYamlFile(dir + "/right.yaml"));
  const std::string gt_path = dir + "/ground_truth.json";
  std::ifstream in(gt_path);
  if (!in)
  {
    throw std::runtime_error("cannot read " + gt_path);
  }
  nlohmann::json gt;
  try
  {
    gt = nlohmann::json::parse(in);
    for (const auto& f : gt.at("frames"))
    {
      for (const char* side : {"left", "right"})
      {
        const std::string path = dir + "/" + f.at(side).get<std::string>();
        cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
        if (img.empty())
        {
          throw std::runtime_error("cannot read image " + path);
        }
        (std::string(side) == "left" ? s.left : s.right).push_back(img);
      }
      const auto& t = f.at("t_m");
      const auto& q = f.at("q_xyzw");
      Pose p;
      p.t = Eigen::Vector3d(t.at(0), t.at(1), t.at(2));
      p.q = Eigen::Quaterniond(q.at(3), q.at(0), q.at(1), q.at(2)).normalized();
      s.truth.push_back(p);
    }
  }
  catch (const nlohmann::json::exception& e)
  {
    throw std::runtime_error(gt_path + ": " + e.what());
  }
  return s;
}

std::string defaultSceneCache()
{
  if (const char* env = std::getenv("SGP_POVRAY_CACHE"); env && *env)
  {
    return env;
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
  {
    return std::string(xdg) + "/stereo_ga_pose/povray";
  }
  const char* home = std::getenv("HOME");
  return std::string(home && *home ? home : "/tmp") + "/.cache/stereo_ga_pose/povray";
}

int removeStaleSceneParts(const std::string& cache)
{
  int removed = 0;
  std::error_code ec;
  for (const std::filesystem::directory_entry& e : std::filesystem::directory_iterator(cache, ec))
  {
    const std::string name = e.path().filename().string();
    const std::size_t at = name.rfind(".part");
    const std::string pid = at == std::string::npos ? std::string() : name.substr(at + 5);
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos)
    {
      continue;
    }
    // kill(pid, 0) sends nothing: ESRCH says no such process (a live one, or one of another user, is left alone).
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH)
    {
      std::error_code rm;
      removed += std::filesystem::remove_all(e.path(), rm) > 0 && !rm ? 1 : 0;
    }
  }
  return removed;
}

SceneSet povraySceneSet(const std::string& script, const std::string& cache, const std::string& kind, int count,
                        int seed, const std::string& model, const std::string& background, bool marker)
{
  const std::string dir = cache + "/" + kind + "_" + std::to_string(count) +
                          (seed == 1 ? std::string() : "_s" + std::to_string(seed)) +
                          (background == "room" ? std::string() : "_" + background) + (marker ? "" : "_no_marker");
  if (!std::filesystem::exists(dir + "/ground_truth.json"))
  {
    if (script.empty())
    {
      throw std::runtime_error("no scene set in " + dir + " and scripts/povray_scenes.py not found to render it");
    }
    // Rendered beside the cache's folder and moved into place whole: test processes side by side (sharded tests,
    // make -j) that want the same set never read a half-written one. A process that finds the set there once its
    // own render ends keeps the one there.
    removeStaleSceneParts(cache);
    const std::string part = dir + ".part" + std::to_string(::getpid());
    const std::string cmd = "/usr/bin/python3 '" + script + "' '" + part + "' --poses " + kind + " --count " +
                            std::to_string(count) + " --seed " + std::to_string(seed) +
                            (model.empty() ? std::string() : " --model '" + model + "'") + " --background " +
                            background + (marker ? "" : " --no-marker") + " >/dev/null";
    if (std::system(cmd.c_str()) != 0)
    {
      throw std::runtime_error(cmd + " failed: is POV-Ray installed (Debian's povray)" +
                               (background == "room" ? "?" : ", and plasma-workspace-wallpapers?"));
    }
    std::error_code ec;
    std::filesystem::rename(part, dir, ec);  // fails where a set is there: another process's, kept
    if (ec && !std::filesystem::exists(dir + "/ground_truth.json"))
    {
      std::filesystem::remove_all(dir, ec);  // not a set: an unfinished one an older build left
      std::filesystem::rename(part, dir, ec);
    }
    std::filesystem::remove_all(part, ec);  // gone where it was moved into place
  }
  return loadSceneSet(dir);
}

std::string povrayScript()
{
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n <= 0)
  {
    return std::string();
  }
  const std::filesystem::path p =
      std::filesystem::path(std::string(exe, static_cast<std::size_t>(n))).parent_path() / "povray_scenes.py";
  return std::filesystem::exists(p) ? p.string() : std::string();
}

cv::Mat degradeFrame(const cv::Mat& clean, std::mt19937_64& rng, double noise_sigma, int jpeg_quality)
{
  cv::Mat out = clean;  // shared until a step below makes its own: `clean` is never written
  if (noise_sigma > 0.0)
  {
    out = cv::Mat();
    cv::theRNG().state = rng();
    cv::Mat n(clean.size(), CV_16SC(clean.channels()));
    cv::randn(n, 0, noise_sigma);
    cv::Mat f;
    clean.convertTo(f, n.type());
    cv::add(f, n, f);
    f.convertTo(out, clean.type());
  }
  if (jpeg_quality >= 1 && jpeg_quality <= 100)
  {
    std::vector<uchar> jpg;
    cv::imencode(".jpg", out, jpg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality});
    out = cv::imdecode(jpg, cv::IMREAD_COLOR);
  }
  return out;
}

}  // namespace stereo_ga_pose
