// paper_experiment: the paper's experiment (Section 4.2, Tables 3-5) reproduced on a render. The 4-ball
// marker 700 mm in front of the left camera on its optical axis, facing it; 24 evaluation points per area;
// the GA's best individual at generations 0, 5, 25 and 50 over N seeds, beside the paper's single run.
#include <CLI/CLI.hpp>
#include <iostream>

#include "common.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/genetic_search.h"
#include "stereo_ga_pose/core/search_strategy.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

using namespace stereo_ga_pose;

namespace
{
constexpr int kRows[4] = {0, 5, 25, 50};
// The paper's Tables 3, 4 and 5: fitness, position (mm) and posture (n1, n2, n3) of its one run.
constexpr double kPaperFitness[4] = {0.010417, 0.125000, 0.203125, 0.428175};
constexpr double kPaperPosition[4][3] = {
    {240.62, -14.84, 963.04}, {309.18, -147.56, 839.50}, {-52.34, -17.68, 927.39}, {-17.38, -34.38, 701.32}};
constexpr double kPaperPosture[4][3] = {
    {0.0529, 0.1744, 0.0255}, {0.0023, -0.0097, 0.0265}, {-0.0062, -0.1920, 0.0264}, {0.0442, -0.0376, -0.0238}};

struct Column
{
  std::vector<double> v;
  std::string text(const char* fmt) const
  {
    char buf[96];
    std::snprintf(buf, sizeof(buf), fmt, median(v), percentile(v, 0.25), percentile(v, 0.75));
    return buf;
  }
};

// One row of our table: per seed, the best individual at that generation.
struct Row
{
  Column fitness, pos[3], posture[3];
};

void printTable(const std::string& title, const std::vector<Row>& rows, int seeds)
{
  std::printf("\n%s: median [25 %%, 75 %%] over %d seeds, beside the paper's one run\n", title.c_str(), seeds);
  std::printf("%-4s | %-9s %-28s | %-27s %-s\n", "gen", "paper F", "ours F", "paper X, Y, Z (mm)", "ours X, Y, Z (mm)");
  for (int r = 0; r < 4; ++r)
  {
    const Row& row = rows[static_cast<std::size_t>(r)];
    std::printf("%-4d | %-9.6f %-28s | %7.2f %8.2f %8.2f    %s  %s  %s\n", kRows[r], kPaperFitness[r],
                row.fitness.text("%.6f [%.3f, %.3f]").c_str(), kPaperPosition[r][0], kPaperPosition[r][1],
                kPaperPosition[r][2], row.pos[0].text("%.2f [%.1f, %.1f]").c_str(),
                row.pos[1].text("%.2f [%.1f, %.1f]").c_str(), row.pos[2].text("%.2f [%.1f, %.1f]").c_str());
  }
  std::printf("%-4s | %-27s | %-s\n", "gen", "paper n1, n2, n3", "ours n1, n2, n3 (quaternion x, y, z)");
  for (int r = 0; r < 4; ++r)
  {
    const Row& row = rows[static_cast<std::size_t>(r)];
    std::printf("%-4d | %8.4f %8.4f %8.4f | %s  %s  %s\n", kRows[r], kPaperPosture[r][0], kPaperPosture[r][1],
                kPaperPosture[r][2], row.posture[0].text("%.4f [%.3f, %.3f]").c_str(),
                row.posture[1].text("%.4f [%.3f, %.3f]").c_str(), row.posture[2].text("%.4f [%.3f, %.3f]").c_str());
  }
}
}  // namespace

int main(int argc, char** argv)
{
  CLI::App app{
      "The paper's experiment: the marker 700 mm in front of the camera on its optical axis, the GA's best "
      "individual at generations 0, 5, 25 and 50 over N seeds, beside the paper's Tables 3-5."};
  int seeds = 20;
  std::string model_path;
  app.add_option("--seeds", seeds, "GA seeds (runs) per configuration")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  app.add_option("--model", model_path, "object model YAML (default: the package's 4-ball marker, the paper's)");
  CLI11_PARSE(app, argc, argv);
  try
  {
    ObjectModel model = tools::loadModelOrDefault(model_path);
    model.sampling.inner_points = model.sampling.outer_points = 24;  // the paper's 24 points per area
    const StereoRenderer renderer(model, RenderOptions());
    Pose truth;
    truth.t = Eigen::Vector3d(0.0, 0.0, 0.7);
    cv::Mat l, r;
    renderer.render(truth, SceneExtras(), 1, &l, &r);
    const LabelImage labels[2] = {classify(l, PixelOrder::BGR, model.colors),
                                  classify(r, PixelOrder::BGR, model.colors)};
    const EvaluationSetup setup = EvaluationSetup::build(model, renderer.rig());
    std::printf(
        "scene: marker at (0, 0, 700) mm facing the left camera, 640x480, f = %.0f px, b = %.0f mm; fitness of "
        "the true pose %.6f\n",
        renderer.rig().fx(0), 1000 * renderer.rig().baseline(), fitnessFromCounts(countPose(setup, labels, truth)));
    for (const auto& [title, params] :
         {std::make_pair(std::string("paper preset (40 individuals, 50 generations)"), EstimatorParams::paperPreset()),
          std::make_pair(std::string("default GA settings (one cold run, 50 generations)"), EstimatorParams())})
    {
      const std::unique_ptr<FitnessBackend> backend = makeBackend(namedBackend("cpu"));
      backend->configure(setup);
      backend->upload(labels[0], labels[1]);
      std::vector<Row> rows(4);
      Column final_error;
      for (int s = 1; s <= seeds; ++s)
      {
        GaParams ga = params.ga;
        ga.seed = static_cast<std::uint64_t>(s);
        GeneticSearch search(ga, *backend);
        search.setAnchors(
            [&]
            {
              std::vector<Eigen::Vector3d> a;
              for (const auto& sp : model.spheres)
              {
                a.push_back(sp.center);
              }
              return a;
            }());
        const GeneticSearch::Result res = search.run(coldSearchSpace(params, renderer.rig()), 50);
        for (int k = 0; k < 4; ++k)
        {
          const std::size_t g = std::min(static_cast<std::size_t>(kRows[k]), res.best_pose_per_generation.size() - 1);
          Row& row = rows[static_cast<std::size_t>(k)];
          row.fitness.v.push_back(res.best_per_generation[g]);
          Pose p = res.best_pose_per_generation[g];
          Eigen::Quaterniond q = p.q.normalized();
          if (q.w() < 0)
          {
            q.coeffs() = -q.coeffs();
          }
          for (int a = 0; a < 3; ++a)
          {
            row.pos[a].v.push_back(1000 * p.t(a));
            row.posture[a].v.push_back(q.vec()(a));
          }
        }
        final_error.v.push_back(1000 * (res.best_pose_per_generation.back().t - truth.t).norm());
      }
      printTable(title, rows, seeds);
      std::printf("error of the generation-50 best against the truth: %s mm\n",
                  final_error.text("%.2f [%.2f, %.2f]").c_str());
    }
    // The whole default pipeline (pyramid, restarts, refinement) on the same pair, for comparison.
    Column err, ms;
    for (int s = 1; s <= seeds; ++s)
    {
      EstimatorParams p;
      p.ga.seed = static_cast<std::uint64_t>(s);
      const auto est = makePoseEstimator(model, renderer.rig(), p);
      const PoseEstimate e = est->estimate(l, r, PixelOrder::BGR);
      err.v.push_back(e.valid ? 1000 * (e.pose.t - truth.t).norm() : 1e9);
      ms.v.push_back(e.timing.total_ms);
    }
    std::printf(
        "\nthe default estimator (pyramid, restarts, refinement) on the same pair: error %s mm, %s ms a frame\n",
        err.text("%.3f [%.3f, %.3f]").c_str(), ms.text("%.1f [%.1f, %.1f]").c_str());
  }
  catch (const std::exception& e)
  {
    std::cerr << "paper_experiment: error: " << e.what() << std::endl;
    return tools::kBadInput;
  }
  return 0;
}
