// render: the synthetic stereo renderer as a tool. Writes PNG pairs, the two calibration YAMLs and a
// ground-truth JSON for random poses or a moving sequence. Deterministic by seed.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "common.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

using namespace stereo_ga_pose;

int main(int argc, char** argv)
{
  CLI::App app{"Render a model at random poses (or a moving sequence) as rectified stereo PNG pairs."};
  RenderOptions ro;
  std::vector<std::string> model_paths;
  std::string out_dir;
  int count = 5;
  std::uint64_t seed = 1;
  std::vector<double> z_range{0.5, 1.0};
  double max_angle = 45.0, fps = 30.0;
  bool sequence = false;
  app.add_option("--model", model_paths,
                 "object model YAML (default: the package's 4-ball marker); give it again for a scene of several "
                 "markers, each at its own random pose, apart in both images")
      ->allow_extra_args(false);
  app.add_option("--out", out_dir, "output folder (created)")->required();
  app.add_option("--count", count, "number of pairs")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "seed for poses, scene and noise")->capture_default_str();
  app.add_option("--z-range", z_range, "depth range of random poses, metres")->expected(2)->capture_default_str();
  app.add_option("--max-angle", max_angle, "largest tilt from facing the camera, degrees")->capture_default_str();
  app.add_flag("--sequence", sequence, "a smooth moving sequence instead of independent random poses");
  app.add_option("--fps", fps, "frame rate of --sequence")->capture_default_str();
  app.add_option("--width", ro.width, "image width")->capture_default_str();
  app.add_option("--height", ro.height, "image height")->capture_default_str();
  app.add_option("--focal", ro.focal_px, "focal length, pixels")->capture_default_str();
  app.add_option("--baseline", ro.baseline_m, "stereo baseline, metres")->capture_default_str();
  tools::addSceneOptions(app, ro);
  std::string rig_kind = "ideal";
  bool rectified = false;
  app.add_option(
         "--rig", rig_kind,
         "ideal: a rectified pair; verged: toed-in cameras (1.2, -0.8 deg), 0.4 deg roll, plumb_bob k1 ~ -0.28, "
         "raw images and calibrations with K, D and stereoRectify's R, P")
      ->check(CLI::IsMember({"ideal", "verged"}))
      ->capture_default_str();
  app.add_flag("--rectified", rectified,
               "with --rig verged: also write rect_left/right_NNNN.png, rectified as "
               "stereo_image_proc does");
  try
  {
    app.parse(argc, argv);
  }
  catch (const CLI::CallForHelp& e)
  {
    return app.exit(e);
  }
  catch (const CLI::ParseError& e)
  {
    std::cerr << "render: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }
  try
  {
    std::vector<ObjectModel> models;
    for (const std::string& path : model_paths.empty() ? std::vector<std::string>{""} : model_paths)
    {
      models.push_back(tools::loadModelOrDefault(path));
    }
    const ObjectModel& model = models[0];
    if (models.size() > 1 && sequence)
    {
      throw ConfigError("--sequence moves one marker: give one --model");
    }
    if (rig_kind == "verged")
    {
      ro = RenderOptions::verged(ro);
    }
    StereoRenderer renderer(model, ro);
    std::filesystem::create_directories(out_dir);
    const std::filesystem::path dir(out_dir);
    std::ofstream(dir / "left.yaml") << renderer.left().toYamlString();
    std::ofstream(dir / "right.yaml") << renderer.right().toYamlString();
    std::mt19937_64 rng(seed);
    std::vector<Pose> poses;
    std::vector<std::vector<Pose>> scenes;  // several models: each frame's pose of every marker
    if (models.size() > 1)
    {
      for (int i = 0; i < count; ++i)
      {
        scenes.push_back(renderer.randomApartPoses(models, rng, z_range[0], z_range[1], max_angle));
        poses.push_back(scenes.back()[0]);
      }
    }
    else if (sequence)
    {
      poses = renderer.movingSequence(count, fps, seed);
    }
    else
    {
      for (int i = 0; i < count; ++i)
      {
        poses.push_back(renderer.randomPose(rng, z_range[0], z_range[1], max_angle));
      }
    }
    nlohmann::json gt;
    gt["frame_id"] = model.frame_id;
    gt["seed"] = seed;
    gt["fps"] = fps;
    gt["frames"] = nlohmann::json::array();
    for (int i = 0; i < count; ++i)
    {
      char name[64];
      cv::Mat l, r;
      if (scenes.empty())
      {
        renderer.render(poses[i], renderer.randomExtras(poses[i], rng), seed * 100003 + i, &l, &r);
      }
      else
      {
        renderer.setModel(sceneModel(models, scenes[i]));
        renderer.render(Pose(), renderer.randomExtras(Pose(), rng), seed * 100003 + i, &l, &r);
      }
      std::snprintf(name, sizeof(name), "left_%04d.png", i);
      const std::string ln = name;
      std::snprintf(name, sizeof(name), "right_%04d.png", i);
      const std::string rn = name;
      if (!cv::imwrite((dir / ln).string(), l) || !cv::imwrite((dir / rn).string(), r))
      {
        throw std::runtime_error("cannot write images into '" + out_dir + "'");
      }
      if (rectified && ro.calibrated_rig)
      {
        cv::Mat rl, rr;
        renderer.rectify(l, r, &rl, &rr);
        if (!cv::imwrite((dir / ("rect_" + ln)).string(), rl) || !cv::imwrite((dir / ("rect_" + rn)).string(), rr))
        {
          throw std::runtime_error("cannot write images into '" + out_dir + "'");
        }
      }
      nlohmann::json f = tools::poseJson(poses[i]);
      f["frame"] = i;
      f["left"] = ln;
      f["right"] = rn;
      if (!scenes.empty())
      {
        f["markers"] = nlohmann::json::array();  // every marker's pose; the frame's own keys are the first's
        for (std::size_t m = 0; m < models.size(); ++m)
        {
          nlohmann::json one = tools::poseJson(scenes[i][m]);
          one["frame_id"] = models[m].frame_id;
          f["markers"].push_back(one);
        }
      }
      gt["frames"].push_back(f);
    }
    std::ofstream(dir / "ground_truth.json") << gt.dump(2) << "\n";
    std::cerr << "render: wrote " << count << " pairs, left.yaml, right.yaml, ground_truth.json to " << out_dir
              << std::endl;
  }
  catch (const std::exception& e)
  {
    std::cerr << "render: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }
  return 0;
}
