// estimate: the offline CLI. One JSON object per stereo pair on stdout; logs on stderr; a bad argument or
// file gives a one-line error naming it and exit status 2.
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdlib>
#include <iostream>

#include "common.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/multi_pose_estimator.h"
#include "stereo_ga_pose/core/param_schema.h"

using namespace stereo_ga_pose;

int main(int argc, char** argv)
{
  CLI::App app{"Estimate the pose of a known object in rectified stereo pairs (one JSON line per pair)."};
  std::string left_info, right_info, params_path, backend;
  std::vector<std::string> model_paths;
  std::string seed_text;
  bool track = false, list_backends = false, params_table = false;
  std::vector<std::string> images;
  app.add_flag("--list-backends", list_backends, "print the fitness backends of this build (and why one is missing)");
  app.add_flag("--params-table", params_table,
               "print every parameter (schema) as the markdown table of docs/parameters.md");
  auto* li = app.add_option("--left-info", left_info, "left camera calibration YAML (camera_calibration format)");
  auto* ri = app.add_option("--right-info", right_info, "right camera calibration YAML");
  auto* mo = app.add_option("--model", model_paths,
                            "object model YAML; give it again for more models, each found on one shared "
                            "classification (one JSON object per model per pair, in this order, with \"model\")")
                 ->allow_extra_args(false);
  app.add_option("--params", params_path, "parameter YAML (same file as the ROS node's)");
  auto* backend_opt = app.add_option("--backend", backend, "fitness backend (overrides the params file)");
  auto* seed_opt = app.add_option("--seed", seed_text, "GA random seed, 0 to 2^64-1 (overrides the params file)");
  app.add_flag("--track", track,
               "treat the pairs as consecutive video frames (tracking mode); without it pairs are independent, "
               "whatever tracking.enabled says");
  double max_frame_ms = 0.0;
  auto* budget_opt = app.add_option("--max-frame-ms", max_frame_ms,
                                    "search budget per pair in ms, as the node's ga.max_frame_ms (default: none, so "
                                    "that the same pair and seed give the same pose on any machine)")
                         ->check(CLI::Range(0.0, 100000.0));
  std::string input, extrinsics_path;
  auto* input_opt =
      app.add_option("--input", input,
                     "rectified: images rectified with the calibrations' R, P (projected through P, pose in the "
                     "camera frame); raw: images straight from the cameras, projected through K and D "
                     "(default: the params file's input, else rectified)")
          ->check(CLI::IsMember({"raw", "rectified"}));
  app.add_option("--extrinsics", extrinsics_path,
                 "with --input raw: YAML {rotation: [9] or quaternion: [x, y, z, w], translation: [3]}, "
                 "p_right = R p_left + t, for calibrations that carry no stereo R, P");
  auto* im = app.add_option("images", images, "LEFT1 RIGHT1 [LEFT2 RIGHT2 ...]");
  // Required unless --list-backends asks only what this build has.
  app.callback(
      [&]
      {
        for (auto* o : {li, ri, mo, im})
        {
          if (!list_backends && !params_table && o->count() == 0)
          {
            throw CLI::RequiredError(o->get_name());
          }
        }
      });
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
    std::cerr << "estimate: error: " << e.what() << " (see --help)" << std::endl;
    return tools::kBadInput;
  }
  if (params_table)
  {
    std::cout << parameterTableMarkdown();
    return 0;
  }
  if (list_backends)
  {
    for (const BackendInfo& b : listBackends())
    {
      std::cout << b.name << (b.built ? "" : " (not built)") << ": " << b.description << "\n";
    }
    std::cout << "auto: xrt when an xclbin is given, else an OpenCL GPU or accelerator, else cpu" << std::endl;
    return 0;
  }
  if (images.size() % 2 != 0)
  {
    std::cerr << "estimate: error: images must come in LEFT RIGHT pairs, got " << images.size() << " path(s)"
              << std::endl;
    return tools::kBadInput;
  }

  std::unique_ptr<MultiPoseEstimator> estimator;
  try
  {
    const CameraCalibration l = CameraCalibration::loadYamlFile(left_info);
    const CameraCalibration r = CameraCalibration::loadYamlFile(right_info);
    EstimatorParams params = params_path.empty() ? EstimatorParams() : EstimatorParams::loadFile(params_path);
    if (!*input_opt)
    {
      input = params.node.input;
    }
    if (!extrinsics_path.empty() && input != "raw")
    {
      throw ConfigError("--extrinsics applies to --input raw only (rectified input takes the pose from P)");
    }
    const StereoRig rig = [&]
    {
      try
      {
        if (input == "raw")
        {
          if (!extrinsics_path.empty())
          {
            const RigExtrinsics e = RigExtrinsics::loadYamlFile(extrinsics_path);
            return StereoRig::raw(l, r, &e);
          }
          return StereoRig::raw(l, r);
        }
        return StereoRig(l, r);
      }
      catch (const ConfigError& e)
      {
        throw ConfigError("calibration '" + left_info + "' + '" + right_info + "': " + e.what());
      }
    }();
    std::vector<ObjectModel> models;
    for (const std::string& path : model_paths)
    {
      models.push_back(ObjectModel::loadFile(path));
    }
    if (*backend_opt)
    {
      params.backend = backend;
    }
    if (*seed_opt)
    {
      // Digits only, within 64 bits: "-1" and 2^64 would otherwise wrap silently.
      errno = 0;
      char* end = nullptr;
      const unsigned long long v = std::strtoull(seed_text.c_str(), &end, 10);
      if (seed_text.empty() || seed_text.find_first_not_of("0123456789") != std::string::npos || errno == ERANGE ||
          *end != '\0')
      {
        throw ConfigError("--seed must be an integer from 0 to 18446744073709551615, got '" + seed_text + "'");
      }
      params.ga.seed = v;
    }
    // Offline, a wall-clock budget would make the pose depend on the machine's load: none unless asked for.
    params.ga.max_frame_ms = *budget_opt ? max_frame_ms : 0.0;
    params.tracking.enabled = track;  // pairs on a command line are independent unless --track says otherwise
    std::vector<std::unique_ptr<PoseEstimator>> each;
    for (const ObjectModel& model : models)
    {
      each.push_back(makePoseEstimator(model, rig, params));
    }
    estimator = std::make_unique<MultiPoseEstimator>(std::move(each));
    std::cerr << "estimate: " << estimator->at(0).backendReason() << std::endl;
    std::cerr << "estimate: backend " << estimator->at(0).backend().name() << ", " << params.ga.population
              << " individuals x " << params.ga.generations << " generations"
              << (params.tracking.enabled ? ", tracking" : "") << std::endl;
  }
  catch (const std::exception& e)
  {
    std::cerr << "estimate: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }

  for (std::size_t i = 0; i + 1 < images.size(); i += 2)
  {
    const int frame = static_cast<int>(i / 2);
    if (!track)
    {
      estimator->reset();  // pairs are independent: the same pair and seed give the same pose
    }
    cv::Mat img[2];
    for (int k = 0; k < 2; ++k)
    {
      std::string why;
      img[k] = tools::readImage(images[i + k], &why);
      if (img[k].empty())
      {
        std::cerr << "estimate: error: cannot read image '" << images[i + k] << "' (" << why << ")" << std::endl;
        return tools::kBadInput;
      }
    }
    const cv::Mat &left = img[0], &right = img[1];
    try
    {
      const std::vector<PoseEstimate> all = estimator->estimate(left, right, PixelOrder::BGR);
      for (std::size_t m = 0; m < all.size(); ++m)
      {
        nlohmann::json j = tools::estimateJson(frame, all[m]);
        if (all.size() > 1)
        {
          j["model"] = estimator->at(m).model().frame_id;
          j["excluded"] = all[m].excluded;
        }
        std::cout << j.dump() << std::endl;
      }
    }
    catch (const InputError& e)
    {
      std::cerr << "estimate: error: pair " << frame << " ('" << images[i] << "', '" << images[i + 1]
                << "'): " << e.what() << std::endl;
      return tools::kBadInput;
    }
  }
  return 0;
}
