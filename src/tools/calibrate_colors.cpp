// calibrate_colors: refits the model's colour windows to the balls seen in one or more stereo pairs and writes
// the whole model YAML with its `colors:` refitted. The marker is found with the model's own windows, then with
// widened ones, each also on a grey-world balanced copy of the images (a camera whose white balance is far off);
// or the user gives a box per ball. Exit 2: a bad argument or file (one line naming it); exit 3: the marker was
// found in no pair, or the colours cannot be separated (one line saying why).
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <array>
#include <cstdio>
#include <iostream>
#include <map>

#include "common.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/color_calibration.h"
#include "stereo_ga_pose/core/errors.h"

using namespace stereo_ga_pose;

namespace
{
constexpr int kNotFound = 3;

struct Box
{
  int pair, camera, sphere;
  cv::Rect rect;
};

// boxes: [{pair: 0, camera: left|right, sphere: NAME, box: [x, y, width, height]}, ...]
std::vector<Box> loadBoxes(const std::string& path, const ObjectModel& model, std::size_t pairs)
{
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(path);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError("boxes file '" + path + "': " + e.what());
  }
  const YAML::Node list = root["boxes"];
  if (!list || !list.IsSequence() || list.size() == 0)
  {
    throw ConfigError("boxes file '" + path +
                      "': field 'boxes' must be a non-empty list of {pair, camera, sphere, box}");
  }
  std::vector<Box> out;
  for (std::size_t i = 0; i < list.size(); ++i)
  {
    const std::string f = path + ": field 'boxes[" + std::to_string(i) + "].";
    const YAML::Node b = list[i];
    try
    {
      Box box{};
      box.pair = b["pair"] ? b["pair"].as<int>() : 0;
      if (box.pair < 0 || static_cast<std::size_t>(box.pair) >= pairs)
      {
        throw ConfigError(f + "pair' must name one of the " + std::to_string(pairs) + " pair(s) given (0-based)");
      }
      const std::string cam = b["camera"] ? b["camera"].as<std::string>() : "";
      if (cam != "left" && cam != "right")
      {
        throw ConfigError(f + "camera' must be left or right");
      }
      box.camera = cam == "left" ? 0 : 1;
      const std::string sphere = b["sphere"] ? b["sphere"].as<std::string>() : "";
      box.sphere = -1;
      for (std::size_t s = 0; s < model.spheres.size(); ++s)
      {
        box.sphere = model.spheres[s].name == sphere ? static_cast<int>(s) : box.sphere;
      }
      if (box.sphere < 0)
      {
        throw ConfigError(f + "sphere' names no sphere of the model: '" + sphere + "'");
      }
      const YAML::Node r = b["box"];
      if (!r || !r.IsSequence() || r.size() != 4)
      {
        throw ConfigError(f + "box' must be [x, y, width, height] in pixels");
      }
      box.rect = cv::Rect(r[0].as<int>(), r[1].as<int>(), r[2].as<int>(), r[3].as<int>());
      if (box.rect.width < 2 || box.rect.height < 2)
      {
        throw ConfigError(f + "box' must be at least 2x2 pixels");
      }
      out.push_back(box);
    }
    catch (const YAML::Exception& e)
    {
      throw ConfigError(f + "' is malformed: " + e.what());
    }
  }
  return out;
}

std::string windowText(const ColorClass& c)
{
  char buf[120];
  std::snprintf(buf, sizeof buf, "hue [%5.1f, %5.1f]  S >= %.2f  V >= %.2f", c.hue_lo_deg, c.hue_hi_deg,
                c.min_saturation, c.min_value);
  return buf;
}
}  // namespace

int main(int argc, char** argv)
{
  CLI::App app{"Refit the model's colour windows to the balls in stereo pairs and write the model YAML."};
  std::string left_info, right_info, model_path, out_path, boxes_path, params_path;
  std::vector<std::string> images;
  app.add_option("--left-info", left_info, "left camera calibration YAML")->required();
  app.add_option("--right-info", right_info, "right camera calibration YAML")->required();
  app.add_option("--model", model_path, "object model YAML whose colours are refitted")->required();
  app.add_option("--out", out_path, "where to write the refitted model YAML")->required();
  app.add_option("--boxes", boxes_path,
                 "YAML {boxes: [{pair: 0, camera: left, sphere: red_ball, box: [x, y, width, height]}, ...]}: the "
                 "balls' pixels come from these boxes instead of from a found pose");
  app.add_option("--params", params_path, "parameter YAML (input: raw | rectified, backend, min_fitness)");
  app.add_option("images", images, "LEFT1 RIGHT1 [LEFT2 RIGHT2 ...]")->required();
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
    std::cerr << "calibrate_colors: error: " << e.what() << " (see --help)" << std::endl;
    return tools::kBadInput;
  }
  if (images.size() % 2 != 0)
  {
    std::cerr << "calibrate_colors: error: images must come in LEFT RIGHT pairs, got " << images.size() << " path(s)"
              << std::endl;
    return tools::kBadInput;
  }
  const std::size_t pairs = images.size() / 2;

  ObjectModel model;
  EstimatorParams params;
  std::unique_ptr<StereoRig> rig;
  std::vector<Box> boxes;
  std::vector<std::array<cv::Mat, 2>> img(pairs);
  try
  {
    const CameraCalibration l = CameraCalibration::loadYamlFile(left_info);
    const CameraCalibration r = CameraCalibration::loadYamlFile(right_info);
    params = params_path.empty() ? EstimatorParams() : EstimatorParams::loadFile(params_path);
    params.tracking.enabled = false;
    params.ga.max_frame_ms = 0.0;  // offline: the same pairs give the same windows on any machine
    try
    {
      rig = std::make_unique<StereoRig>(params.node.input == "raw" ? StereoRig::raw(l, r) : StereoRig(l, r));
    }
    catch (const ConfigError& e)
    {
      throw ConfigError("calibration '" + left_info + "' + '" + right_info + "': " + e.what());
    }
    model = ObjectModel::loadFile(model_path);
    if (!boxes_path.empty())
    {
      boxes = loadBoxes(boxes_path, model, pairs);
    }
    for (std::size_t i = 0; i < images.size(); ++i)
    {
      std::string why;
      cv::Mat m = tools::readImage(images[i], &why);
      const CameraCalibration& c = rig->camera(static_cast<int>(i % 2));
      if (m.empty())
      {
        throw ConfigError("cannot read image '" + images[i] + "' (" + why + ")");
      }
      if (m.cols != c.width || m.rows != c.height)
      {
        throw ConfigError("image '" + images[i] + "' is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                          " but its calibration says " + std::to_string(c.width) + "x" + std::to_string(c.height));
      }
      img[i / 2][i % 2] = m;
    }
  }
  catch (const std::exception& e)
  {
    std::cerr << "calibrate_colors: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }

  // The pixels of each colour's balls.
  std::vector<ColorSamples> samples(model.colors.size());
  std::vector<bool> used(pairs, false);
  // The model's own windows: the first finder, and the "before" of the report.
  const std::unique_ptr<PoseEstimator> as_is = makePoseEstimator(model, *rig, params);
  if (!boxes.empty())
  {
    for (const Box& b : boxes)
    {
      try
      {
        sampleInBox(img[static_cast<std::size_t>(b.pair)][static_cast<std::size_t>(b.camera)], PixelOrder::BGR, b.rect,
                    &samples[static_cast<std::size_t>(model.spheres[static_cast<std::size_t>(b.sphere)].color)]);
      }
      catch (const InputError& e)
      {
        std::cerr << "calibrate_colors: error: " << boxes_path << ": pair " << b.pair << " "
                  << (b.camera == 0 ? "left" : "right") << " " << model.spheres[static_cast<std::size_t>(b.sphere)].name
                  << ": " << e.what() << std::endl;
        return tools::kBadInput;
      }
      used[static_cast<std::size_t>(b.pair)] = true;
    }
  }
  else
  {
    // Finders, most faithful first: the model's windows, widened windows, each on the images as they are and
    // on grey-world balanced copies.
    // Each estimator is built once, the balanced copies once per pair when first needed.
    const std::unique_ptr<PoseEstimator> widened = makePoseEstimator(widenedColors(model, 15.0, 0.8), *rig, params);
    struct Finder
    {
      std::string what;
      PoseEstimator* estimator;
      bool balance;
    };
    const std::vector<Finder> finders = {{"the model's windows", as_is.get(), false},
                                         {"windows widened by 15 degrees", widened.get(), false},
                                         {"the model's windows on grey-world balanced images", as_is.get(), true},
                                         {"widened windows on grey-world balanced images", widened.get(), true}};
    double best_fitness = -1.0;
    for (std::size_t i = 0; i < pairs; ++i)
    {
      std::array<cv::Mat, 2> balanced;
      for (const Finder& f : finders)
      {
        if (f.balance && balanced[0].empty())
        {
          balanced = {greyWorldBalanced(img[i][0]), greyWorldBalanced(img[i][1])};
        }
        const std::array<cv::Mat, 2>& in = f.balance ? balanced : img[i];
        f.estimator->reset();  // pairs are independent
        const PoseEstimate e = f.estimator->estimate(in[0], in[1], PixelOrder::BGR);
        best_fitness = std::max(best_fitness, e.fitness);
        if (e.valid)
        {
          std::cerr << "calibrate_colors: pair " << i << ": marker found with " << f.what << " (fitness " << e.fitness
                    << ")" << std::endl;
          const cv::Mat both[2] = {img[i][0], img[i][1]};
          sampleAtPose(model, *rig, both, PixelOrder::BGR, e.search_pose, &samples);
          used[i] = true;
          break;
        }
      }
      if (!used[i])
      {
        std::cerr << "calibrate_colors: pair " << i << ": marker not found" << std::endl;
      }
    }
    if (std::find(used.begin(), used.end(), true) == used.end())
    {
      std::cerr << "calibrate_colors: error: the marker was found in no pair (best fitness " << best_fitness
                << " < min_fitness " << params.min_fitness
                << " with the model's and widened windows, on the images and grey-world balanced); "
                   "draw a box per ball and pass --boxes"
                << std::endl;
      return kNotFound;
    }
  }

  ColorCalibration cal;
  try
  {
    cal = fitColors(model, samples);
  }
  catch (const ConfigError& e)
  {
    std::cerr << "calibrate_colors: error: cannot fit the colours: " << e.what() << std::endl;
    return kNotFound;
  }
  ObjectModel fitted = model;
  fitted.colors = cal.colors();
  try
  {
    fitted.saveFile(out_path, model_path + " with its colours refitted by calibrate_colors to " + images[0] + " ...");
  }
  catch (const ConfigError& e)
  {
    std::cerr << "calibrate_colors: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }

  std::printf(
      "colour     before                                    after                                     "
      "inner px  ring px  inside before/after  ring before/after\n");
  for (const ColorFit& f : cal.fits)
  {
    std::printf("%-10s %-41s %-41s %8d %8d  %5.1f %% / %5.1f %%      %5.1f %% / %5.1f %%%s%s\n", f.name.c_str(),
                windowText(f.before).c_str(), windowText(f.after).c_str(), f.inner_pixels, f.ring_pixels,
                100 * f.inner_match_before, 100 * f.inner_match_after, 100 * f.ring_match_before,
                100 * f.ring_match_after, f.note.empty() ? "" : "  note: ", f.note.c_str());
  }
  // Before and after on every pair given (the pairs used for the fit are marked).
  int valid_before = 0, valid_after = 0;
  PoseEstimator* before = as_is.get();
  const auto after = makePoseEstimator(fitted, *rig, params);
  for (std::size_t i = 0; i < pairs; ++i)
  {
    before->reset();
    after->reset();
    const PoseEstimate b = before->estimate(img[i][0], img[i][1], PixelOrder::BGR);
    const PoseEstimate a = after->estimate(img[i][0], img[i][1], PixelOrder::BGR);
    valid_before += b.valid;
    valid_after += a.valid;
    std::printf("pair %zu%s: fitness %.3f (%s) -> %.3f (%s)\n", i, used[i] ? " (fitted)" : "", b.fitness,
                b.valid ? "found" : "not found", a.fitness, a.valid ? "found" : "not found");
  }
  std::printf("found: %d of %zu pairs before, %d after; model written to %s\n", valid_before, pairs, valid_after,
              out_path.c_str());
  return 0;
}
