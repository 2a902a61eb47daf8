// accuracy: renders random stereo pairs and reports the success rate and median errors of the estimator
// against ground truth, for the paper preset and the project defaults (or a given params file).
#include "stereo_ga_pose/render/accuracy.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "common.h"
#include "stereo_ga_pose/core/errors.h"

using namespace stereo_ga_pose;

namespace
{
/// --save-frames: each pair as it was estimated, in `render`'s layout (left_NNNN.png, right_NNNN.png, left.yaml,
/// right.yaml, ground_truth.json), each frame's result beside its truth, so that `estimate` replays a miss.
class PairSaver
{
 public:
  explicit PairSaver(std::filesystem::path dir, const std::string& frame_id) : dir_(std::move(dir))
  {
    std::filesystem::create_directories(dir_);
    gt_["frame_id"] = frame_id;
    gt_["frames"] = nlohmann::json::array();
  }
  void operator()(const AccuracyPair& p)
  {
    if (gt_["frames"].empty())
    {
      for (int cam = 0; cam < 2; ++cam)
      {
        const std::filesystem::path yaml = dir_ / (cam == 0 ? "left.yaml" : "right.yaml");
        if (!(std::ofstream(yaml) << p.rig->camera(cam).toYamlString()))
        {
          throw std::runtime_error("--save-frames: cannot write '" + yaml.string() + "'");
        }
      }
      gt_["input"] = p.rig->isRaw() ? "raw" : "rectified";  // estimate --input
    }
    char name[2][32];
    std::snprintf(name[0], sizeof name[0], "left_%04d.png", p.index);
    std::snprintf(name[1], sizeof name[1], "right_%04d.png", p.index);
    for (int cam = 0; cam < 2; ++cam)
    {
      const std::filesystem::path png = dir_ / name[cam];
      if (!cv::imwrite(png.string(), cam == 0 ? p.left : p.right))
      {
        throw std::runtime_error("--save-frames: cannot write '" + png.string() + "'");
      }
    }
    nlohmann::json f = tools::poseJson(p.truth);
    f["frame"] = p.index;
    f["left"] = name[0];
    f["right"] = name[1];
    f["result"] = {{"ok", p.estimate->valid},
                   {"success", p.error->success},
                   {"fitness", p.estimate->fitness},
                   {"stop", stopReasonName(p.estimate->stop)},
                   {"translation_mm", 1000 * p.error->translation_m},
                   {"rotation_deg", p.error->rotation_deg}};
    gt_["frames"].push_back(f);
  }
  void finish() const
  {
    const std::filesystem::path json = dir_ / "ground_truth.json";
    if (!(std::ofstream(json) << gt_.dump(2) << "\n"))
    {
      throw std::runtime_error("--save-frames: cannot write '" + json.string() + "'");
    }
  }

 private:
  std::filesystem::path dir_;
  nlohmann::json gt_;
};
}  // namespace

namespace
{
// The figures every JSON line of a set of pairs carries (a row of --conditions, or the one set).
nlohmann::json reportJson(const stereo_ga_pose::AccuracyReport& r)
{
  return {{"success_rate", r.success_rate},
          {"median_translation_mm", 1000 * r.median_translation_m},
          {"median_rotation_deg", r.median_rotation_deg},
          {"median_ms", r.median_ms},
          {"p90_translation_mm", 1000 * r.p90_translation_m},
          {"mean_error_mm", {1000 * r.mean_error_m.x(), 1000 * r.mean_error_m.y(), 1000 * r.mean_error_m.z()}},
          {"nees_position_mean", r.nees_position_mean},
          {"nees_position_above95", r.nees_position_above95},
          {"nees_rotation_mean", r.nees_rotation_mean},
          {"nees_rotation_above95", r.nees_rotation_above95},
          {"centre_rms_px", r.centre_rms_px},
          {"centre_normalized_rms", r.centre_normalized_rms}};
}
}  // namespace

int main(int argc, char** argv)
{
  CLI::App app{"Accuracy of the estimator on rendered stereo pairs at random poses."};
  AccuracyOptions o;
  std::vector<std::string> model_paths;
  std::string params_path;
  bool json = false, verbose = false;
  app.add_flag("-v,--verbose", verbose, "one line per pair");
  app.add_option("--model", model_paths,
                 "object model YAML (default: the package's 4-ball marker); give it again for scenes of several "
                 "markers, apart in the images: each model alone and all together on one classification")
      ->allow_extra_args(false);
  std::string scene_model_path;
  app.add_option("--scene-model", scene_model_path,
                 "model the scenes are drawn with (default: --model); e.g. the original model when --model is "
                 "its calibrate_colors refit");
  app.add_option("--params", params_path, "parameter YAML; without it both the paper preset and the defaults run");
  app.add_option("--pairs", o.pairs, "number of rendered pairs")->capture_default_str();
  app.add_option("--seed", o.seed, "scene seed")->capture_default_str();
  app.add_option("--max-angle", o.max_angle_deg, "largest tilt from facing the camera, degrees")->capture_default_str();
  tools::addSceneOptions(app, o.render);
  app.add_option_function<std::vector<double>>(
         "--z-range",
         [&](const std::vector<double>& z)
         {
           o.z_min = z[0];
           o.z_max = z[1];
         },
         "depth range of the poses, metres (default 0.5 1.0)")
      ->expected(2)
      ->check(CLI::Range(0.05, 20.0));
  bool conditions = false;
  app.add_flag("--conditions", conditions,
               "one table row per room condition (clean, casts, a hidden ball, a pole, distractors, blur, far, "
               "near, dim light with noise, glossy balls through JPEG) and, for the ideal rig, per condition of real "
               "photographs behind the marker (POV-Ray: photo_wall, photo_card, photo_same_hue, photo_dim, "
               "photo_no_marker; needs povray and plasma-workspace-wallpapers), --pairs each, instead of one set");
  std::string only;
  app.add_option("--condition", only, "with --conditions: only this row (e.g. far)");
  bool paired = false;
  app.add_flag("--paired-timing", paired,
               "with --conditions: time each row's pairs again against the clean row's, in turn pass by pass, the "
               "fastest of 3 runs each (JSON paired_median_ms, paired_clean_median_ms, ms_vs_clean): a ratio the "
               "machine's drift between rows does not move");
  app.add_flag("--json", json, "one JSON object per configuration instead of text");
  std::string save_dir;
  app.add_option("--save-frames", save_dir,
                 "write every pair as it was estimated (noise, JPEG and rectification done) into this folder, in "
                 "render's layout with each frame's result beside its truth; with --conditions one folder per row, "
                 "with two configurations one per configuration; estimate on a pair then replays it");
  std::string rig_kind = "ideal";
  app.add_option(
         "--rig", rig_kind,
         "ideal: a rectified pair; verged: toed-in cameras (1.2, -0.8 deg), 0.4 deg roll, k1 ~ -0.28, raw images")
      ->check(CLI::IsMember({"ideal", "verged"}))
      ->capture_default_str();
  app.add_option("--input", o.input, "for --rig verged: raw (through K and D) or rectified (stereo_image_proc's way)")
      ->check(CLI::IsMember({"raw", "rectified"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (rig_kind == "verged")
  {
    o.render = RenderOptions::verged(o.render);
  }
  const auto printFrames = [](const AccuracyReport& r)
  {
    for (std::size_t i = 0; i < r.frames.size(); ++i)
    {
      const auto& f = r.frames[i];
      std::printf(
          "  pair %2zu %s err %8.2f mm %7.2f deg  fitness %.3f (truth %.3f)  %.1f ms (classify %.1f, search %.1f, "
          "refine %.1f)  %d attempt(s), %d seed(s), "
          "stop %s, %d refined, %d seen, NEES %.1f %.1f\n",
          i, f.success ? "ok  " : "FAIL", 1000 * f.translation_m, f.rotation_deg, f.fitness, f.truth_fitness, f.ms,
          f.stages.classify_ms, f.stages.search_ms, f.stages.refine_ms, f.attempts, f.seeds, stopReasonName(f.stop),
          f.spheres_refined, f.spheres_seen, f.nees_position, f.nees_rotation);
    }
  };
  try
  {
    std::vector<ObjectModel> models;
    for (const std::string& path : model_paths.empty() ? std::vector<std::string>{""} : model_paths)
    {
      models.push_back(tools::loadModelOrDefault(path));
    }
    const ObjectModel& model = models[0];
    if (!scene_model_path.empty())
    {
      o.scene_model = ObjectModel::loadFile(scene_model_path);
    }
    std::vector<std::pair<std::string, EstimatorParams>> configs;
    if (params_path.empty())
    {
      configs = {{"paper_preset", EstimatorParams::paperPreset()}, {"defaults", EstimatorParams()}};
    }
    else
    {
      configs = {{params_path, EstimatorParams::loadFile(params_path)}};
    }
    if (paired && !conditions)
    {
      throw ConfigError("--paired-timing times --conditions rows against the clean row: give --conditions");
    }
    // With both configurations, each gets its own folder.
    const auto saveFolder = [&](const std::string& config)
    { return configs.size() > 1 ? std::filesystem::path(save_dir) / config : std::filesystem::path(save_dir); };
    if (models.size() > 1)
    {
      if (!save_dir.empty())
      {
        throw ConfigError("--save-frames writes one marker's frames: give one --model");
      }
      if (conditions || rig_kind != "ideal" || !scene_model_path.empty())
      {
        throw ConfigError(
            "several --model: the ideal rig's scenes only (no --conditions, --rig verged, --scene-model)");
      }
      for (const auto& [name, params] : configs)
      {
        const MultiAccuracyReport r = measureMultiAccuracy(models, params, o);
        if (json)
        {
          nlohmann::json j{{"config", name},
                           {"pairs", o.pairs},
                           {"claimed_twice", r.claimed_twice},
                           {"alone_cold_ms", r.alone_cold_ms},
                           {"together_cold_ms", r.together_cold_ms},
                           {"alone_tracked_ms", r.alone_tracked_ms},
                           {"together_tracked_ms", r.together_tracked_ms},
                           {"extra_cold", r.extra_cold},
                           {"extra_tracked", r.extra_tracked},
                           {"alone_classify_ms", r.alone_classify_ms},
                           {"together_classify_ms", r.together_classify_ms},
                           {"models", nlohmann::json::array()}};
          for (std::size_t m = 0; m < models.size(); ++m)
          {
            j["models"].push_back({{"model", r.models[m]},
                                   {"together_search_ms", r.together_search_ms[m]},
                                   {"together_refine_ms", r.together_refine_ms[m]},
                                   {"alone_success_rate", r.alone[m].success_rate},
                                   {"together_success_rate", r.together[m].success_rate},
                                   {"alone_valid_but_wrong", r.alone[m].valid_but_wrong},
                                   {"together_valid_but_wrong", r.together[m].valid_but_wrong},
                                   {"alone_median_translation_mm", 1000 * r.alone[m].median_translation_m},
                                   {"together_median_translation_mm", 1000 * r.together[m].median_translation_m}});
          }
          std::cout << j.dump() << std::endl;
          continue;
        }
        std::printf(
            "%s, %d scenes of %zu markers\n| model | alone | together | valid but wrong (alone, together) | "
            "median mm (alone, together) | median deg (alone, together) |\n|---|---|---|---|---|---|\n",
            name.c_str(), o.pairs, models.size());
        for (std::size_t m = 0; m < models.size(); ++m)
        {
          const AccuracyReport &a = r.alone[m], &t = r.together[m];
          std::printf("| %s | %.1f %% | %.1f %% | %d, %d | %.2f, %.2f | %.2f, %.2f |\n", r.models[m].c_str(),
                      100 * a.success_rate, 100 * t.success_rate, a.valid_but_wrong, t.valid_but_wrong,
                      1000 * a.median_translation_m, 1000 * t.median_translation_m, a.median_rotation_deg,
                      t.median_rotation_deg);
        }
        std::printf("frames with a ball claimed twice: %d\n", r.claimed_twice);
        std::printf("median ms, cold: %s alone %.2f, all %zu together %.2f; the others add %.2f of their cost alone\n",
                    r.models[0].c_str(), r.alone_cold_ms, models.size(), r.together_cold_ms, r.extra_cold);
        std::printf(
            "median ms, tracked: %s alone %.2f, all %zu together %.2f; the others add %.2f of their cost "
            "alone\n",
            r.models[0].c_str(), r.alone_tracked_ms, models.size(), r.together_tracked_ms, r.extra_tracked);
        std::printf("median ms of a cold frame: classification %.2f alone (%s), %.2f shared;", r.alone_classify_ms,
                    r.models[0].c_str(), r.together_classify_ms);
        for (std::size_t m = 0; m < r.models.size(); ++m)
        {
          std::printf("%s %s search %.2f refinement %.2f", m ? "," : "", r.models[m].c_str(), r.together_search_ms[m],
                      r.together_refine_ms[m]);
        }
        std::printf("\n");
      }
      return 0;
    }
    if (conditions)
    {
      for (const auto& [name, params] : configs)
      {
        if (!json)
        {
          std::printf(
              "%s, %d pairs per condition\n| condition | success | valid but wrong | median mm | median deg | p90 mm | "
              "bias z mm "
              "| NEES pos (> 95 %%) | NEES rot (> 95 %%) | centre px (/ sigma) | median ms |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|\n",
              name.c_str(), o.pairs);
        }
        std::vector<std::pair<std::string, AccuracyOptions>> rows = roomConditions(o);
        if (rig_kind == "ideal")
        {
          const auto photo = photoConditions(o);
          rows.insert(rows.end(), photo.begin(), photo.end());
        }
        std::vector<std::pair<std::string, PairedTiming>> timed;  // --paired-timing, for the text's second table
        CapturedPairs clean_pairs;                                // --paired-timing: the clean row's pairs, once
        for (const auto& [condition, co] : rows)
        {
          if (!only.empty() && condition != only)
          {
            continue;
          }
          AccuracyReport r;
          std::optional<PairSaver> saver;
          AccuracyOptions run = co;
          if (!save_dir.empty())
          {
            saver.emplace(saveFolder(name) / condition, model.frame_id);
          }
          // --paired-timing times the pairs this measurement makes, against the clean row's (the first row),
          // captured when it was measured, or measured once for it when --condition left it out.
          const bool first_row = condition == rows.front().first;
          CapturedPairs captured;
          CapturedPairs* const capture = paired ? (first_row ? &clean_pairs : &captured) : nullptr;
          if (saver || capture)
          {
            run.on_pair = [&saver, capture](const AccuracyPair& p)
            {
              if (saver)
              {
                (*saver)(p);
              }
              if (capture)
              {
                (*capture)(p);
              }
            };
          }
          try
          {
            r = measureAccuracy(model, params, run);
          }
          catch (const std::runtime_error& e)
          {
            if (co.povray_background.empty() || !only.empty())
            {
              throw;
            }
            std::fprintf(stderr, "accuracy: %s skipped: %s\n", condition.c_str(), e.what());
            continue;
          }
          if (saver)
          {
            saver->finish();
          }
          if (verbose)
          {
            printFrames(r);
          }
          std::optional<PairedTiming> pt;
          if (paired && !first_row)
          {
            if (!clean_pairs.rig)
            {
              AccuracyOptions clean = rows.front().second;
              clean.on_pair = std::ref(clean_pairs);
              measureAccuracy(model, params, clean);
            }
            pt = timePairs(model, params, captured, clean_pairs);
            timed.emplace_back(condition, *pt);
          }
          const int ok = static_cast<int>(std::lround(r.success_rate * co.pairs));
          if (json)
          {
            nlohmann::json j = reportJson(r);
            j["config"] = name;
            j["condition"] = condition;
            j["pairs"] = co.pairs;
            j["valid_but_wrong"] = r.valid_but_wrong;
            if (pt)
            {
              j["paired_median_ms"] = pt->row_ms;
              j["paired_clean_median_ms"] = pt->other_ms;
              j["ms_vs_clean"] = pt->ratio;
            }
            std::cout << j.dump() << std::endl;
          }
          else
          {
            std::printf(
                "| %s | %d/%d (%.1f %%) | %d | %.2f | %.2f | %.2f | %+.2f | %.2f (%.0f %%) | %.2f (%.0f %%) | %.3f "
                "(%.2f) | "
                "%.1f |\n",
                condition.c_str(), ok, co.pairs, 100 * r.success_rate, r.valid_but_wrong, 1000 * r.median_translation_m,
                r.median_rotation_deg, 1000 * r.p90_translation_m, 1000 * r.mean_error_m.z(), r.nees_position_mean,
                100 * r.nees_position_above95, r.nees_rotation_mean, 100 * r.nees_rotation_above95, r.centre_rms_px,
                r.centre_normalized_rms, r.median_ms);
            std::fflush(stdout);
          }
        }
        if (!json && !timed.empty())
        {
          std::printf(
              "\nmedian cold frame, each row's pairs and the clean row's estimated in turn, pass by pass (fastest of 3 "
              "runs each)\n| condition | median ms | clean row's median ms | ratio |\n|---|---|---|---|\n");
          for (const auto& [condition, t] : timed)
          {
            std::printf("| %s | %.2f | %.2f | %.2f |\n", condition.c_str(), t.row_ms, t.other_ms, t.ratio);
          }
        }
      }
      return 0;
    }
    for (const auto& [name, params] : configs)
    {
      std::optional<PairSaver> saver;
      AccuracyOptions run = o;
      if (!save_dir.empty())
      {
        saver.emplace(saveFolder(name), model.frame_id);
        run.on_pair = std::ref(*saver);
      }
      const AccuracyReport r = measureAccuracy(model, params, run);
      if (saver)
      {
        saver->finish();
      }
      if (verbose)
      {
        printFrames(r);
      }
      if (json)
      {
        nlohmann::json j = reportJson(r);
        j["config"] = name;
        j["rig"] = rig_kind;
        j["input"] = o.input;
        j["pairs"] = o.pairs;
        j["p90_rotation_deg"] = r.p90_rotation_deg;
        j["spread_mm"] = {1000 * r.spread_m.x(), 1000 * r.spread_m.y(), 1000 * r.spread_m.z()};
        std::cout << j.dump() << std::endl;
      }
      else
      {
        std::printf(
            "%-14s pairs %d  success %.1f %% (<= %.0f mm, <= %.0f deg)  median %.2f mm  %.2f deg  %.1f ms/frame\n",
            name.c_str(), o.pairs, 100 * r.success_rate, 1000 * o.success_translation_m, o.success_rotation_deg,
            1000 * r.median_translation_m, r.median_rotation_deg, r.median_ms);
        std::printf("%-14s p90 %.2f mm %.2f deg  bias (x, y, z) %+.2f %+.2f %+.2f mm  spread %.2f %.2f %.2f mm\n", "",
                    1000 * r.p90_translation_m, r.p90_rotation_deg, 1000 * r.mean_error_m.x(),
                    1000 * r.mean_error_m.y(), 1000 * r.mean_error_m.z(), 1000 * r.spread_m.x(), 1000 * r.spread_m.y(),
                    1000 * r.spread_m.z());
        std::printf(
            "%-14s NEES position mean %.2f, %.0f %% above the 95 %% bound; rotation mean %.2f, %.0f %% above"
            " (consistent: 3, 5 %%)\n",
            "", r.nees_position_mean, 100 * r.nees_position_above95, r.nees_rotation_mean,
            100 * r.nees_rotation_above95);
        std::printf("%-14s blob centres at the true pose: %.3f px RMS, %.2f of their sigma (%d measured)\n", "",
                    r.centre_rms_px, r.centre_normalized_rms, r.centres_measured);
      }
    }
  }
  catch (const std::exception& e)
  {
    std::cerr << "accuracy: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }
  return 0;
}
