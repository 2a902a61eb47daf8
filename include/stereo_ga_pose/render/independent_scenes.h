// Scenes this package did not render: the stereo pairs of scripts/povray_scenes.py (POV-Ray: Phong-shaded balls
// with highlights in a textured room), read back with their ground truth, and the camera's degradations (pixel
// noise, JPEG) a consumer adds per frame. The tests and the bench share them.
#pragma once

#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
struct SceneSet
{
  std::string dir;
  StereoRig rig;
  std::vector<cv::Mat> left, right;  // BGR, as written
  std::vector<Pose> truth;           // the marker in the left camera's frame
};

/// A directory in the layout of `render` and scripts/povray_scenes.py: left.yaml, right.yaml,
/// ground_truth.json (frames with left, right, t_m, q_xyzw). Throws std::runtime_error naming the file.
SceneSet loadSceneSet(const std::string& dir);

/// Where rendered scene sets are kept between runs: $SGP_POVRAY_CACHE, else $XDG_CACHE_HOME/stereo_ga_pose/povray,
/// else ~/.cache/stereo_ga_pose/povray.
std::string defaultSceneCache();

/// `script` --poses `kind` --count `count` --seed `seed` [--model `model`] [--background `background`]
/// [--no-marker] rendered once into cache/<kind>_<count>[_s<seed>][_<background>][_no_marker] (seed 1 and the
/// room keep the short name) and loaded. `background`: room, or photo_wall, photo_card, photo_same_hue,
/// photo_dim (real photographs from plasma-workspace-wallpapers behind the marker). Throws std::runtime_error
/// when the script or POV-Ray fails, or no photographs are installed.
SceneSet povraySceneSet(const std::string& script, const std::string& cache, const std::string& kind, int count,
                        int seed = 1, const std::string& model = "", const std::string& background = "room",
                        bool marker = true);

/// Removes the unfinished renders in `cache` (<set>.part<pid> folders) of processes no longer running: a render
/// killed mid-way leaves one, never read. povraySceneSet() calls it before it renders. Returns how many it removed.
int removeStaleSceneParts(const std::string& cache);

/// scripts/povray_scenes.py beside this program (install: lib/stereo_ga_pose/, devel: a link there), or "".
std::string povrayScript();

/// A camera's frame from a clean render: Gaussian pixel noise of `noise_sigma` (0: none) and, with `jpeg_quality`
/// in 1..100, a JPEG round trip at that quality (OpenCV's 4:2:0 chroma). Deterministic in `rng`.
cv::Mat degradeFrame(const cv::Mat& clean, std::mt19937_64& rng, double noise_sigma, int jpeg_quality);

}  // namespace stereo_ga_pose
