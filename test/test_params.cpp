// The parameter schema and its loader: the template file, the paper preset, errors that name the key, and
// that the .cfg, the table in docs/parameters.md and a node's `rosparam dump` agree with the schema.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "stereo_ga_pose/core/param_schema.h"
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
  EXPECT_DOUBLE_EQ(p.z_max, 2.0);  // the default search reaches 2 m
  EXPECT_TRUE(p.tracking.enabled) << "the node's template tracks (video)";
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
  // Several models: a list of paths, and the single-model settings they cannot share.
  bad("models: a.yaml\n", {"models", "list"});
  bad("models: [a.yaml, \"\"]\n", {"models[1]", "empty"});
  bad("model: a.yaml\nmodels: [b.yaml]\n", {"model", "models", "not both"});
  bad("models: [a.yaml, b.yaml]\nchild_frame_id: x\n", {"child_frame_id", "several models"});
  bad("models: [a.yaml, b.yaml]\ncolors_file: c.yaml\n", {"colors_file", "several models"});
  bad("models: [a.yaml, b.yaml]\ncolors: {adapt: true}\n", {"colors.adapt", "single model"});
  EXPECT_EQ(EstimatorParams::fromYamlString("models: [a.yaml, b.yaml]\n", "p.yaml").node.models,
            (std::vector<std::string>{"a.yaml", "b.yaml"}));
  expectError<ConfigError>([] { EstimatorParams::loadFile("/nonexistent/p.yaml"); }, {"/nonexistent/p.yaml"});
}

namespace
{
std::string readText(const std::string& path)
{
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(Schema, DynamicReconfigureMatchesTheSchema)
{
  // Every gen.add(...) of the .cfg names a schema parameter through its reconfigure name, with the same
  // default and range; every live parameter of the schema is in the .cfg; none is named like a YAML map.
  const std::string cfg = readText(sourcePath("cfg/StereoGaPose.cfg"));
  const std::regex add(
      R"re(gen\.add\("(\w+)",\s*(\w+),\s*\d+,\s*"[^"]*",\s*([^,\)]+)(?:,\s*([^,\)]+),\s*([^,\)]+))?\))re");
  const EstimatorParams defaults;
  std::set<std::string> seen;
  for (auto it = std::sregex_iterator(cfg.begin(), cfg.end(), add); it != std::sregex_iterator(); ++it)
  {
    const std::string name = (*it)[1], type = (*it)[2], def = (*it)[3];
    const ParamSpec* spec = nullptr;
    for (const auto& s : parameterSchema())
    {
      spec = s.reconfigure == name ? &s : spec;
    }
    ASSERT_NE(spec, nullptr) << name << " is in the .cfg but no schema parameter has it as its reconfigure name";
    seen.insert(name);
    for (const char* map : {"ga", "search", "tracking", "refine", "opencl", "xrt"})
    {
      EXPECT_NE(name, map) << "a reconfigure name must not collide with a YAML map";
    }
    if (type == "bool_t")
    {
      EXPECT_EQ(spec->type, "bool") << name;
      EXPECT_EQ(def == "True" ? "true" : "false", spec->show(defaults)) << name << " default";
      continue;
    }
    EXPECT_EQ(type == "int_t" ? "int" : "double", spec->type) << name;
    EXPECT_DOUBLE_EQ(std::stod(def), spec->numbers(defaults)[0]) << name << " default";
    ASSERT_TRUE((*it)[4].matched) << name << " needs a range";
    EXPECT_DOUBLE_EQ(std::stod((*it)[4]), spec->min) << name << " min";
    EXPECT_DOUBLE_EQ(std::stod((*it)[5]), spec->max) << name << " max";
  }
  for (const auto& s : parameterSchema())
  {
    if (!s.reconfigure.empty())
    {
      EXPECT_TRUE(seen.count(s.reconfigure)) << s.reconfigure << " (" << s.path << ") is missing from the .cfg";
    }
  }
}

TEST(Schema, DocumentedTableIsTheSchemasTable)
{
  const std::string doc = readText(sourcePath("docs/parameters.md"));
  EXPECT_NE(doc.find(parameterTableMarkdown()), std::string::npos)
      << "docs/parameters.md's table is out of date; regenerate it with `estimate --params-table`:\n"
      << parameterTableMarkdown();
}

TEST(Schema, TemplateFileHoldsEverySettingAtItsDefault)
{
  // config/stereo_ga_pose.yaml is the node's parameter template: every schema path is in it, at the schema's
  // default, except tracking.enabled (on for the node's video; the CLI decides by --track).
  const YAML::Node root = YAML::LoadFile(sourcePath("config/stereo_ga_pose.yaml"));
  const EstimatorParams defaults;
  EstimatorParams file = EstimatorParams::loadFile(sourcePath("config/stereo_ga_pose.yaml"));
  EXPECT_TRUE(file.tracking.enabled);
  file.tracking.enabled = defaults.tracking.enabled;
  for (const auto& s : parameterSchema())
  {
    const std::size_t dot = s.path.find('.');
    const YAML::Node n = dot == std::string::npos ? root[s.path] : root[s.path.substr(0, dot)][s.path.substr(dot + 1)];
    EXPECT_TRUE(n.IsDefined()) << s.path << " is missing from config/stereo_ga_pose.yaml";
    EXPECT_EQ(s.show(file), s.show(defaults)) << s.path;
  }
}

TEST(Schema, OldReconfigureNamesAreRefusedWithTheirNewName)
{
  const auto bad = [](const char* text, std::initializer_list<const char*> parts)
  { expectError<ConfigError>([&] { EstimatorParams::fromYamlString(text, "dump.yaml"); }, parts); };
  bad("tracking: true\n", {"'tracking' was renamed", "tracking.enabled", "tracking_enabled"});
  bad("refine: false\n", {"'refine' was renamed", "refine_enabled"});
  bad("population: 80\n", {"'population' was renamed", "ga.population", "ga_population"});
  bad("min_fitnes: 0.3\n", {"unknown parameter 'min_fitnes'", "closest: 'min_fitness', a typo?"});
}

TEST(Schema, ATypoInASectionNameIsAnErrorNamingTheSection)
{
  const auto bad = [](const char* text, std::initializer_list<const char*> parts)
  { expectError<ConfigError>([&] { EstimatorParams::fromYamlString(text, "p.yaml"); }, parts); };
  bad("trackng: {enabled: true}\n", {"p.yaml", "unknown section 'trackng'", "closest: 'tracking', a typo?"});
  bad("gaa: {population: 80}\n", {"unknown section 'gaa'", "closest: 'ga'"});
  bad("refne: {enabled: false}\n", {"unknown section 'refne'", "closest: 'refine'"});
  // A map that is no section and no other component's namespace is refused too.
  bad("my_settings: {a: 1}\n", {"unknown section 'my_settings'", "namespaces: debug_image, left, right"});
  // image_transport's namespaces stay allowed.
  EXPECT_NO_THROW(
      EstimatorParams::fromYamlString("debug_image: {compressed: {format: png}}\nleft: {a: 1}\n", "p.yaml"));
}

TEST(Schema, ANodesParameterDumpLoads)
{
  // What `rosparam dump` of a running node holds: the YAML, the node's own keys, dynamic_reconfigure's mirrors
  // (ignored: the nested path is what counts) and other components' namespaces.
  const EstimatorParams p = EstimatorParams::fromYamlString(
      "ga: {population: 80}\nga_population: 50\ntracking: {enabled: true}\ntracking_enabled: true\n"
      "refine_enabled: false\npublish_tf: false\nmodel: /tmp/m.yaml\nqueue_size: 7\nimage_transport: compressed\n"
      "debug_image: {compressed: {format: jpeg}}\n",
      "dump.yaml");
  EXPECT_EQ(p.ga.population, 80);
  EXPECT_TRUE(p.tracking.enabled);
  EXPECT_TRUE(p.refine.enabled);
  EXPECT_FALSE(p.node.publish_tf);
  EXPECT_EQ(p.node.model, "/tmp/m.yaml");
  EXPECT_EQ(p.node.queue_size, 7);
}

TEST(Schema, UpperBoundsStopRunawaySettings)
{
  const auto bad = [](const char* text, const char* field) {
    expectError<ConfigError>([&] { EstimatorParams::fromYamlString(text, "p.yaml"); }, {field, "must be in"});
  };
  bad("ga: {generations: 1000000000}\n", "ga.generations");
  bad("tracking: {generations: 1000000000}\n", "tracking.generations");
  bad("refine: {iterations: 1000000000}\n", "refine.iterations");
  bad("refine: {window_scale: 1.0e300}\n", "refine.window_scale");
  bad("ga: {population: 1000000}\n", "ga.population");
  bad("ga: {population: 100000}\n", "ga.population");  // one generation would take tens of ms
}
