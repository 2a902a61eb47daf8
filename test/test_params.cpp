#include <gtest/gtest.h>

#include "stereo_ga_pose/core/pose_estimator.h"
#include "test_util.h"

using namespace stereo_ga_pose;

TEST(Params, TemplateFileLoadsWithItsDefaults)
{
  const EstimatorParams p = EstimatorParams::loadFile(sourcePath("config/stereo_ga_pose.yaml"));
  const EstimatorParams d;
  EXPECT_EQ(p.backend, d.backend);
  EXPECT_EQ(p.ga.population, d.ga.population);
  EXPECT_EQ(p.ga.generations, d.ga.generations);
  EXPECT_EQ(p.ga.seed, d.ga.seed);
  EXPECT_EQ(p.dilation_px, d.dilation_px);
  EXPECT_DOUBLE_EQ(p.min_fitness, d.min_fitness);
  EXPECT_DOUBLE_EQ(p.z_min, 0.3);
  EXPECT_DOUBLE_EQ(p.z_max, 1.5);
  EXPECT_EQ(p.tracking.enabled, d.tracking.enabled);
  EXPECT_EQ(p.refine.enabled, d.refine.enabled);
}

TEST(Params, PaperPreset)
{
  const EstimatorParams p = EstimatorParams::fromYamlString("preset: paper\nga: {seed: 5}\n", "p.yaml");
  EXPECT_EQ(p.ga.population, 40);
  EXPECT_EQ(p.ga.generations, 50);
  EXPECT_EQ(p.ga.seed, 5u);
  EXPECT_FALSE(p.refine.enabled);
  EXPECT_EQ(p.dilation_px, std::vector<int>{0});
}

TEST(Params, OverridesAndNodeKeysAreIgnored)
{
  const EstimatorParams p = EstimatorParams::fromYamlString(
      "queue_size: 2\nbackend: cpu_reference\nmin_fitness: 0.3\nsearch: {mode: box, x_range: [-0.2, 0.2], z_range: "
      "[0.4, "
      "1.0]}\ntracking: {enabled: true, generations: 4}\n",
      "p.yaml");
  EXPECT_EQ(p.backend, "cpu_reference");
  EXPECT_DOUBLE_EQ(p.min_fitness, 0.3);
  EXPECT_EQ(p.search_mode, SearchSpace::Mode::Box);
  EXPECT_DOUBLE_EQ(p.x_max, 0.2);
  EXPECT_DOUBLE_EQ(p.z_min, 0.4);
  EXPECT_TRUE(p.tracking.enabled);
  EXPECT_EQ(p.tracking.generations, 4);
}

TEST(Params, ErrorsNameTheKey)
{
  const auto bad = [](const char* text, std::initializer_list<const char*> parts)
  { expectError<ConfigError>([&] { EstimatorParams::fromYamlString(text, "p.yaml"); }, parts); };
  bad("ga: {populaton: 10}\n", {"p.yaml", "ga.populaton", "known:"});
  bad("ga: {population: many}\n", {"ga.population", "integer"});
  bad("ga: {population: 1}\n", {"ga.population"});
  bad("min_fitness: 0.9\n", {"min_fitness"});
  bad("search: {z_range: [1.0, 0.5]}\n", {"search.z_range"});
  bad("search: {mode: sphere}\n", {"search.mode"});
  bad("search: {dilation_px: [8, 4]}\n", {"search.dilation_px"});
  bad("tracking: {enabled: maybe}\n", {"tracking.enabled"});
  bad("preset: fast\n", {"preset"});
  bad("ga: [1, 2]\n", {"'ga' must be a map"});
  expectError<ConfigError>([] { EstimatorParams::loadFile("/nonexistent/p.yaml"); }, {"/nonexistent/p.yaml"});
}
