#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "stereo_ga_pose/core/object_model.h"
#include "test_util.h"

using namespace stereo_ga_pose;

namespace
{
const char* kGood = R"(
frame_id: marker
colors:
  red:  {hue_deg: [340, 20], min_saturation: 0.35, min_value: 0.15}
  blue: {hue_deg: [205, 250]}
spheres:
  - {name: a, color: red,  center: [0.06, 0, 0], radius: 0.015}
  - {name: b, color: blue, center: [0, 0.05, 0], radius: 0.02}
)";

std::string replaced(const std::string& from, const std::string& to)
{
  std::string s = kGood;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

void expectModelError(const std::string& text, std::initializer_list<const char*> parts)
{
  expectError<ConfigError>([&] { ObjectModel::fromYamlString(text, "m.yaml"); }, parts);
}
}  // namespace

TEST(ObjectModel, DefaultMarkerLoads)
{
  const ObjectModel m = defaultModel();
  EXPECT_EQ(m.frame_id, "marker");
  ASSERT_EQ(m.colors.size(), 4u);
  ASSERT_EQ(m.spheres.size(), 4u);
  EXPECT_EQ(m.colors[0].name, "red");
  EXPECT_FLOAT_EQ(m.colors[0].hue_lo_deg, 340.0f);
  EXPECT_FLOAT_EQ(m.colors[0].hue_hi_deg, 20.0f);
  EXPECT_EQ(m.spheres[3].name, "yellow_ball");
  EXPECT_EQ(m.colors[m.spheres[3].color].name, "yellow");
  EXPECT_DOUBLE_EQ(m.spheres[3].center.z(), -0.045);
  EXPECT_DOUBLE_EQ(m.spheres[0].radius, 0.015);
  EXPECT_EQ(m.sampling.inner_points, 24);
  EXPECT_EQ(m.sampling.outer_points, 24);
  EXPECT_EQ(m.pointsPerCamera(), 192);
}

TEST(ObjectModel, OptionalFieldsDefault)
{
  const ObjectModel m = ObjectModel::fromYamlString(kGood, "m.yaml");
  EXPECT_FLOAT_EQ(m.colors[1].min_saturation, 0.0f);
  EXPECT_EQ(m.sampling.inner_points, 24);
  EXPECT_EQ(m.spheres[1].color, 1);
}

TEST(ObjectModel, ErrorsNameTheField)
{
  expectModelError(replaced("spheres:", "balls:"), {"m.yaml", "missing field 'spheres'"});
  expectModelError(replaced("radius: 0.015", "radius: big"), {"m.yaml", "spheres[0].radius", "number"});
  expectModelError(replaced("color: blue", "color: purple"), {"spheres[1].color", "unknown colour 'purple'", "red"});
  expectModelError(replaced("radius: 0.02", "radius: 0"), {"spheres[1].radius", "positive"});
  expectModelError(replaced("radius: 0.02", "radius: -1"), {"spheres[1].radius", "positive"});
  expectModelError(replaced("[205, 250]", "[205, 400]"), {"colors.blue.hue_deg[1]", "[0, 360]"});
  expectModelError(replaced("[340, 20]", "[-5, 20]"), {"colors.red.hue_deg[0]", "[0, 360]"});
  expectModelError(replaced("center: [0.06, 0, 0]", "center: [0.06, 0]"), {"spheres[0].center", "3 numbers"});
  expectModelError(replaced("{hue_deg: [205, 250]}", "{hue: [205, 250]}"), {"colors.blue.hue_deg"});
  expectModelError(replaced("min_saturation: 0.35", "min_saturation: 1.5"), {"colors.red.min_saturation"});
  expectModelError("colors: {red: {hue_deg: [0, 10]}}\nspheres: []\n", {"spheres", "empty"});
  expectModelError("", {"m.yaml"});
  expectModelError("spheres: [\n", {"m.yaml", "YAML"});
}

TEST(ObjectModel, AtMostEightColours)
{
  std::string text = "colors:\n";
  for (int i = 0; i < 9; ++i)
  {
    text += "  c" + std::to_string(i) + ": {hue_deg: [" + std::to_string(i * 10) + ", " + std::to_string(i * 10 + 5) +
            "]}\n";
  }
  text += "spheres:\n  - {color: c0, center: [0, 0, 0], radius: 0.01}\n";
  expectModelError(text, {"at most 8"});
}

TEST(ObjectModel, MissingFileIsNamed)
{
  expectError<ConfigError>([] { ObjectModel::loadFile("/nonexistent/model.yaml"); }, {"/nonexistent/model.yaml"});
}

TEST(Model, BoundsKeepTheFitnessScaleAndSaneSizes)
{
  const std::string base =
      "colors: {red: {hue_deg: [340, 20]}}\nspheres:\n  - {color: red, center: [0, 0, 0], radius: RADIUS}\n";
  const auto model = [&](const std::string& radius, const std::string& extra)
  {
    std::string t = base;
    t.replace(t.find("RADIUS"), 6, radius);
    return ObjectModel::fromYamlString(t + extra, "m.yaml");
  };
  EXPECT_NO_THROW(model("0.015", "sampling: {inner_points: 16, outer_points: 16}\n"));
  expectError<ConfigError>([&] { model("0.015", "sampling: {inner_points: 24, outer_points: 7}\n"); },
                           {"m.yaml", "must be equal"});
  expectError<ConfigError>([&] { model("0.015", "sampling: {inner_points: 100000, outer_points: 100000}\n"); },
                           {"m.yaml", "sampling.inner_points"});
  expectError<ConfigError>([&] { model("1e9", ""); }, {"m.yaml", "radius"});
  expectError<ConfigError>(
      [&]
      {
        ObjectModel::fromYamlString(
            "colors: {red: {hue_deg: [340, 20]}}\nspheres: []\nspheres:\n  - {color: red, center: [0, 0, 0], "
            "radius: 0.01}\n",
            "m.yaml");
      },
      {"m.yaml", "duplicate key 'spheres'"});
}

TEST(Model, AnAliasBombIsRefusedQuicklyNamingTheFile)
{
  // "Billion laughs": nine levels of ten aliases, under spheres: and under an unknown key.
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 9; ++i)
  {
    const std::string prev = "*a" + std::to_string(i - 1);
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [" + prev;
    for (int k = 1; k < 10; ++k)
    {
      bomb += ", " + prev;
    }
    bomb += "]\n";
  }
  for (const char* where : {"spheres: *a8\n", "unknown_key: *a8\n"})
  {
    try
    {
      ObjectModel::fromYamlString(bomb + where, "bomb.yaml");
      ADD_FAILURE() << "an alias bomb was accepted";
    }
    catch (const ConfigError& e)
    {
      EXPECT_NE(std::string(e.what()).find("bomb.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("aliases"), std::string::npos) << e.what();
    }
  }
}

// saveFile (the node's ~colors_file, calibrate_colors --out) writes atomically, replaces only a model it wrote,
// and never follows a symlink: the node often runs as root.
TEST(Model, SavingReplacesOnlyAModelThisPackageWroteAndNeverFollowsASymlink)
{
  const ObjectModel m = ObjectModel::fromYamlString(kGood, "good");
  const std::string dir = testing::TempDir() + "sgp_save_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str()), 0);
  const auto write = [](const std::string& path, const std::string& text) { std::ofstream(path) << text; };
  const auto read = [](const std::string& path)
  {
    std::ifstream in(path);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };

  // A new file, then replaced by the next save (its own).
  const std::string own = dir + "/colors.yaml";
  m.saveFile(own, "first");
  ObjectModel changed = m;
  changed.colors[0].min_value = 0.3f;
  changed.saveFile(own, "second");
  const std::string text = read(own);
  EXPECT_EQ(text.rfind(ObjectModel::kSavedModelHeader, 0), 0u) << text;
  EXPECT_NE(text.find("second"), std::string::npos);
  EXPECT_NEAR(ObjectModel::fromYamlString(text, own).colors[0].min_value, 0.3f, 1e-6);

  // Anything else is refused and left as it was.
  const std::string secret = dir + "/shadow";
  write(secret, "root:x:0:0\n");
  expectError<ConfigError>([&] { m.saveFile(secret, "x"); },
                           std::vector<std::string>{secret, "not a model YAML", "refusing"});
  EXPECT_EQ(read(secret), "root:x:0:0\n");
  const std::string foreign = dir + "/foreign.yaml";
  write(foreign, kGood);  // a valid model, but a user's own file
  expectError<ConfigError>([&] { m.saveFile(foreign, "x"); },
                           std::vector<std::string>{foreign, "not written by stereo_ga_pose"});
  EXPECT_EQ(read(foreign), kGood);
  const std::string link = dir + "/link.yaml";
  ASSERT_EQ(::symlink(own.c_str(), link.c_str()), 0);
  expectError<ConfigError>([&] { m.saveFile(link, "x"); }, std::vector<std::string>{link, "symlink"});
  const std::string dangling = dir + "/dangling.yaml";
  ASSERT_EQ(::symlink((dir + "/nowhere").c_str(), dangling.c_str()), 0);
  expectError<ConfigError>([&] { m.saveFile(dangling, "x"); }, std::vector<std::string>{dangling, "symlink"});
  EXPECT_NE(::access((dir + "/nowhere").c_str(), F_OK), 0) << "a dangling symlink's target was created";
  expectError<ConfigError>([&] { m.saveFile(dir, "x"); }, std::vector<std::string>{dir, "not a regular file"});
  expectError<ConfigError>([&] { m.saveFile(dir + "/no/such/dir.yaml", "x"); },
                           std::vector<std::string>{dir + "/no/such/dir.yaml"});
  // No temporary file is left behind.
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
  {
    entries += e.path().filename().string().find(".yaml.") == std::string::npos ? 1 : 100;
  }
  EXPECT_EQ(entries, 5) << "a temporary file was left in " << dir;
  std::system(("rm -rf " + dir).c_str());
}
