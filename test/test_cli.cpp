// The CLI contracts: estimate's JSON lines and exit status 2 on bad input; render's outputs; bench --summary.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

namespace
{
struct CmdResult
{
  int status;
  std::string out;
  std::string err;
};

// Every command starts with one of the tools; SGP_TEST_EXEC_WRAPPER goes in front of it (the arm64 tests run the
// tools under qemu-aarch64: scripts/test_arm64.sh).
CmdResult run(const std::string& tool_cmd)
{
  const char* wrapper = std::getenv("SGP_TEST_EXEC_WRAPPER");
  const std::string cmd = wrapper && *wrapper ? std::string(wrapper) + " " + tool_cmd : tool_cmd;
  const std::string err_file = std::filesystem::temp_directory_path() / ("sgp_cli_err_" + std::to_string(::getpid()));
  FILE* p = ::popen((cmd + " 2>" + err_file).c_str(), "r");
  CmdResult r{-1, "", ""};
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0)
  {
    r.out.append(buf.data(), n);
  }
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream e(err_file);
  std::stringstream ss;
  ss << e.rdbuf();
  r.err = ss.str();
  return r;
}

std::vector<std::string> lines(const std::string& s)
{
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);)
  {
    if (!l.empty())
    {
      out.push_back(l);
    }
  }
  return out;
}

/// `cmd` must exit `status` (2: bad input) with exactly one `TOOL: error:` line that contains `needle`.
void expectBad(const std::string& cmd, const std::string& needle, bool no_output = true,
               const std::string& tool = "estimate", int status = 2)
{
  const CmdResult r = run(cmd);
  EXPECT_EQ(r.status, status) << cmd << "\n" << r.err;
  int error_lines = 0;
  for (const auto& l : lines(r.err))
  {
    error_lines += l.rfind(tool + ": error: ", 0) == 0;
  }
  EXPECT_EQ(error_lines, 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  if (no_output)
  {
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

class Cli : public ::testing::Test
{
 protected:
  static void SetUpTestSuite()
  {
    dir_ = std::filesystem::temp_directory_path() / ("sgp_cli_" + std::to_string(::getpid()));
    const CmdResult r = run(std::string(SGP_RENDER_BIN) + " --out " + dir_ + " --count 3 --seed 4");
    ASSERT_EQ(r.status, 0) << r.err;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  static std::string base()
  {
    return std::string(SGP_ESTIMATE_BIN) + " --left-info " + dir_ + "/left.yaml --right-info " + dir_ +
           "/right.yaml --model " + SGP_SOURCE_DIR + "/config/model_4ball.yaml ";
  }
  static std::string pair(int i)
  {
    char b[64];
    std::snprintf(b, sizeof b, "left_%04d.png", i);
    std::string s = dir_ + "/" + b + " ";
    std::snprintf(b, sizeof b, "right_%04d.png", i);
    return s + dir_ + "/" + b + " ";
  }
  static std::string dir_;
};
std::string Cli::dir_;
}  // namespace

TEST_F(Cli, EstimatePrintsOneJsonObjectPerPair)
{
  const CmdResult r = run(base() + pair(0) + pair(1) + pair(2));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto ls = lines(r.out);
  ASSERT_EQ(ls.size(), 3u) << r.out;
  std::ifstream gtf(dir_ + "/ground_truth.json");
  const nlohmann::json gt = nlohmann::json::parse(gtf);
  for (int i = 0; i < 3; ++i)
  {
    const nlohmann::json j = nlohmann::json::parse(ls[i]);
    EXPECT_EQ(j["frame"], i);
    EXPECT_TRUE(j["ok"].get<bool>());
    ASSERT_EQ(j["t_m"].size(), 3u);
    ASSERT_EQ(j["q_xyzw"].size(), 4u);
    for (const char* k : {"fitness", "generations", "ms", "attempts", "seeds", "from_blobs"})
    {
      EXPECT_TRUE(j.contains(k)) << k;
    }
    // Each pair shows the whole marker: its blobs give the first population at least one pose.
    EXPECT_GE(j["seeds"].get<int>(), 1) << ls[i];
    // Why the search ended: found pairs stop at their blob pose (no GA attempt), at ga.stop_fitness or when two
    // attempts agree; offline there is no budget unless --max-frame-ms asks for one.
    const std::string stop = j["stop"].get<std::string>();
    EXPECT_TRUE(stop == "seed" || stop == "stop_fitness" || stop == "agreement" || stop == "restarts") << ls[i];
    EXPECT_GE(j["attempts"].get<int>(), stop == "seed" ? 0 : 1);
    if (stop == "seed")
    {
      EXPECT_EQ(j["attempts"].get<int>(), 0);
      EXPECT_EQ(j["generations"].get<int>(), 0);
      EXPECT_TRUE(j["from_blobs"].get<bool>());
    }
    // The covariance as geometry_msgs/PoseWithCovariance: row-major 6x6, symmetric, positive variances of
    // sub-millimetre to millimetre size at this range.
    ASSERT_EQ(j["cov"].size(), 36u) << ls[i];
    for (int r = 0; r < 6; ++r)
    {
      EXPECT_GT(j["cov"][7 * r].get<double>(), 0.0) << ls[i];
      for (int c = 0; c < 6; ++c)
      {
        EXPECT_NEAR(j["cov"][6 * r + c].get<double>(), j["cov"][6 * c + r].get<double>(), 1e-15) << ls[i];
      }
    }
    EXPECT_LT(std::sqrt(j["cov"][14].get<double>()), 0.01) << "z standard deviation in metres: " << ls[i];
    double err = 0;
    for (int a = 0; a < 3; ++a)
    {
      err += std::pow(j["t_m"][a].get<double>() - gt["frames"][i]["t_m"][a].get<double>(), 2);
    }
    EXPECT_LT(std::sqrt(err), 0.005) << ls[i];
  }
  EXPECT_NE(r.err.find("backend cpu"), std::string::npos) << "logs go to stderr";
}

TEST_F(Cli, TrackAndBackendOptions)
{
  const CmdResult r = run(base() + "--track --backend cpu_reference " + pair(0) + pair(0));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto ls = lines(r.out);
  ASSERT_EQ(ls.size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(ls[1])["generations"], 8) << "the second frame is tracked";
}

TEST(CliModels, SeveralModelsGiveOneObjectPerModelPerPairInOrder)
{
  const std::string dir = std::filesystem::temp_directory_path() / ("sgp_cli_two_" + std::to_string(::getpid()));
  const std::string a = std::string(SGP_SOURCE_DIR) + "/config/model_4ball.yaml",
                    b = std::string(SGP_SOURCE_DIR) + "/config/model_tool.yaml";
  const CmdResult rendered =
      run(std::string(SGP_RENDER_BIN) + " --model " + a + " --model " + b + " --out " + dir + " --count 2 --seed 6");
  ASSERT_EQ(rendered.status, 0) << rendered.err;
  std::ifstream gtf(dir + "/ground_truth.json");
  const nlohmann::json gt = nlohmann::json::parse(gtf);
  const std::string cmd = std::string(SGP_ESTIMATE_BIN) + " --left-info " + dir + "/left.yaml --right-info " + dir +
                          "/right.yaml --model " + b + " --model " + a + " " + dir + "/left_0000.png " + dir +
                          "/right_0000.png " + dir + "/left_0001.png " + dir + "/right_0001.png";
  const CmdResult r = run(cmd);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto ls = lines(r.out);
  ASSERT_EQ(ls.size(), 4u) << r.out;
  for (int k = 0; k < 4; ++k)
  {
    const nlohmann::json j = nlohmann::json::parse(ls[k]);
    const int frame = k / 2, marker = k % 2 == 0 ? 1 : 0;  // the models in the order given: the tool first
    const nlohmann::json& truth = gt["frames"][frame]["markers"][marker];
    EXPECT_EQ(j["frame"], frame);
    EXPECT_EQ(j["model"], truth["frame_id"]) << ls[k];
    EXPECT_TRUE(j["ok"].get<bool>()) << ls[k];
    EXPECT_FALSE(j["excluded"].get<bool>()) << ls[k];
    double err = 0;
    for (int i = 0; i < 3; ++i)
    {
      err += std::pow(j["t_m"][i].get<double>() - truth["t_m"][i].get<double>(), 2);
    }
    EXPECT_LT(std::sqrt(err), 0.005) << ls[k];
  }
  // One model: no "model" key, as before.
  const CmdResult one = run(std::string(SGP_ESTIMATE_BIN) + " --left-info " + dir + "/left.yaml --right-info " + dir +
                            "/right.yaml --model " + a + " " + dir + "/left_0000.png " + dir + "/right_0000.png");
  ASSERT_EQ(one.status, 0) << one.err;
  EXPECT_FALSE(nlohmann::json::parse(lines(one.out).at(0)).contains("model"));
  expectBad(std::string(SGP_ESTIMATE_BIN) + " --left-info " + dir + "/left.yaml --right-info " + dir +
                "/right.yaml --model " + a + " --model " + a + " " + dir + "/left_0000.png " + dir + "/right_0000.png",
            "two models have frame_id 'marker'");
  std::filesystem::remove_all(dir);
}

TEST_F(Cli, BadInputExitsTwoWithOneLineNamingIt)
{
  expectBad(base() + pair(0) + dir_ + "/left_0000.png", "pairs");
  expectBad(base() + dir_ + "/nope.png " + dir_ + "/right_0000.png", "nope.png");
  expectBad(std::string(SGP_ESTIMATE_BIN) + " --left-info /nonexistent.yaml --right-info " + dir_ +
                "/right.yaml --model " + SGP_SOURCE_DIR + "/config/model_4ball.yaml " + pair(0),
            "/nonexistent.yaml");
  expectBad(base() + "--backend warp " + pair(0), "warp");
  expectBad(base() + "--seed -x " + pair(0), "seed");
  expectBad(base() + "--params /nonexistent_params.yaml " + pair(0), "/nonexistent_params.yaml");
  expectBad(std::string(SGP_ESTIMATE_BIN) + " " + pair(0), "--left-info");
}

namespace
{
// A PNG that is only a header claiming width x height (no image data): OpenCV refuses it before decoding.
void writePngHeader(const std::string& path, std::uint32_t width, std::uint32_t height)
{
  const auto be32 = [](std::uint32_t v)
  {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  const auto crc32 = [](const std::string& d)
  {
    std::uint32_t c = 0xFFFFFFFFu;
    for (unsigned char b : d)
    {
      c ^= b;
      for (int k = 0; k < 8; ++k)
      {
        c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
      }
    }
    return c ^ 0xFFFFFFFFu;
  };
  const std::string ihdr = "IHDR" + be32(width) + be32(height) + std::string{8, 2, 0, 0, 0};  // 8-bit RGB
  std::ofstream f(path, std::ios::binary);
  f << std::string("\x89PNG\r\n\x1a\n", 8) << be32(13) << ihdr << be32(crc32(ihdr));
  const std::string idat = "IDAT";
  f << be32(0) << idat << be32(crc32(idat)) << be32(0) << "IEND" << be32(crc32("IEND"));
}
}  // namespace

// Inputs of the reliability campaign that used to abort, hang, wrap or name nothing.
TEST_F(Cli, MalformedInputsAreRefusedByName)
{
  const std::string huge = dir_ + "/huge.png";
  writePngHeader(huge, 40000, 40000);  // 1.6e9 pixels > 2^30
  expectBad(base() + huge + " " + dir_ + "/right_0000.png", "huge.png");
  expectBad(base() + dir_ + "/left_0000.png " + huge, "huge.png");
  {
    // After earlier output: the first pair's line, then the error (no abort).
    const CmdResult r = run(base() + pair(0) + huge + " " + huge);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(lines(r.out).size(), 1u);
    EXPECT_NE(r.err.find("huge.png"), std::string::npos) << r.err;
  }
  expectBad(base() + "--seed -1 " + pair(0), "--seed");
  expectBad(base() + "--seed 18446744073709551616 " + pair(0), "--seed");
  expectBad(std::string(SGP_ESTIMATE_BIN) + " --left-info " + dir_ + "/left.yaml --right-info " + dir_ +
                "/right.yaml --model /dev/zero " + pair(0),
            "/dev/zero");
  expectBad(base() + "--params /dev/zero " + pair(0), "/dev/zero");
  std::ofstream(dir_ + "/bad_backend.yaml") << "backend: warp\n";
  expectBad(base() + "--params " + dir_ + "/bad_backend.yaml " + pair(0), "bad_backend.yaml");
  std::ofstream(dir_ + "/dup.yaml") << "min_fitness: 0.3\nmin_fitness: 0.4\n";
  expectBad(base() + "--params " + dir_ + "/dup.yaml " + pair(0), "duplicate key 'min_fitness'");
  std::ofstream(dir_ + "/seqkey.yaml") << "ga:\n  [1, 2]: 3\n";
  expectBad(base() + "--params " + dir_ + "/seqkey.yaml " + pair(0), "seqkey.yaml");
  std::ofstream(dir_ + "/gens.yaml") << "ga: {generations: 1000000000}\n";
  expectBad(base() + "--params " + dir_ + "/gens.yaml " + pair(0), "ga.generations");
  // The right camera's P[0][3] with the wrong sign: the baseline would lie behind the left camera.
  std::ifstream rin(dir_ + "/right.yaml");
  std::stringstream rs;
  rs << rin.rdbuf();
  std::string right = rs.str();
  const std::size_t minus = right.find(", -", right.find("projection_matrix"));
  ASSERT_NE(minus, std::string::npos) << right;
  right.replace(minus, 3, ", ");
  std::ofstream(dir_ + "/right_flipped.yaml") << right;
  expectBad(std::string(SGP_ESTIMATE_BIN) + " --left-info " + dir_ + "/left.yaml --right-info " + dir_ +
                "/right_flipped.yaml --model " + SGP_SOURCE_DIR + "/config/model_4ball.yaml " + pair(0),
            "right_flipped.yaml");
}

TEST_F(Cli, RenderWritesCalibrationAndGroundTruth)
{
  for (const char* f : {"left.yaml", "right.yaml", "ground_truth.json", "left_0002.png", "right_0002.png"})
  {
    EXPECT_TRUE(std::filesystem::exists(dir_ + "/" + f)) << f;
  }
  std::ifstream gtf(dir_ + "/ground_truth.json");
  const nlohmann::json gt = nlohmann::json::parse(gtf);
  EXPECT_EQ(gt["frames"].size(), 3u);
  EXPECT_EQ(gt["frame_id"], "marker");
}

// accuracy --save-frames: the pairs as estimated (here through noise, JPEG and, on the verged rig, raw through K and
// D), which estimate replays to the row's result; frames the row's budget cut are not compared (estimate runs
// without one).
TEST(AccuracySaveFrames, EstimateReplaysEachSavedPair)
{
  const std::string dir = std::filesystem::temp_directory_path() / ("sgp_acc_" + std::to_string(::getpid()));
  for (const std::string rig : {"ideal", "verged"})
  {
    const std::string out = dir + "/" + rig;
    const CmdResult a = run(std::string(SGP_ACCURACY_BIN) + " --pairs 3 --noise 3 --jpeg 85 --rig " + rig +
                            (rig == "verged" ? " --input raw" : "") + " --params " + SGP_SOURCE_DIR +
                            "/config/stereo_ga_pose.yaml --save-frames " + out);
    ASSERT_EQ(a.status, 0) << a.err;
    std::ifstream gtf(out + "/ground_truth.json");
    ASSERT_TRUE(gtf.good()) << out;
    const nlohmann::json gt = nlohmann::json::parse(gtf);
    ASSERT_EQ(gt["frames"].size(), 3u);
    EXPECT_EQ(gt["input"].get<std::string>(), rig == "verged" ? "raw" : "rectified");
    int compared = 0;
    for (const nlohmann::json& f : gt["frames"])
    {
      if (f["result"]["stop"] == "budget")
      {
        continue;
      }
      const CmdResult e =
          run(std::string(SGP_ESTIMATE_BIN) + " --left-info " + out + "/left.yaml --right-info " + out +
              "/right.yaml --input " + gt["input"].get<std::string>() + " --model " + SGP_SOURCE_DIR +
              "/config/model_4ball.yaml --params " + SGP_SOURCE_DIR + "/config/stereo_ga_pose.yaml " + out + "/" +
              f["left"].get<std::string>() + " " + out + "/" + f["right"].get<std::string>());
      ASSERT_EQ(e.status, 0) << e.err;
      const nlohmann::json j = nlohmann::json::parse(e.out);
      EXPECT_EQ(j["ok"], f["result"]["ok"]) << rig << " frame " << f["frame"];
      EXPECT_NEAR(j["fitness"].get<double>(), f["result"]["fitness"].get<double>(), 1e-9) << rig << " " << f["frame"];
      // The truth is in the left camera's frame, as estimate's pose is: the same error as the row's.
      double err2 = 0.0;
      for (int k = 0; k < 3; ++k)
      {
        err2 += std::pow(j["t_m"][k].get<double>() - f["t_m"][k].get<double>(), 2);
      }
      EXPECT_NEAR(1000 * std::sqrt(err2), f["result"]["translation_mm"].get<double>(), 1e-6)
          << rig << " " << f["frame"];
      ++compared;
    }
    EXPECT_GE(compared, 2) << rig;
  }
  // One marker's frames only.
  const CmdResult two =
      run(std::string(SGP_ACCURACY_BIN) + " --pairs 1 --model " + SGP_SOURCE_DIR + "/config/model_4ball.yaml --model " +
          SGP_SOURCE_DIR + "/config/model_4ball_kite.yaml --save-frames " + dir + "/two");
  EXPECT_NE(two.status, 0);
  EXPECT_NE(two.err.find("--save-frames"), std::string::npos) << two.err;
  std::filesystem::remove_all(dir);
}

// accuracy --paired-timing: a row's median against the clean row's, both rows' pairs estimated in turn; its keys
// beside the row's own, and an error naming the flag without --conditions.
TEST(AccuracyPairedTiming, RatioOfTheTwoRowsMediansInTurn)
{
  const std::string acc = std::string(SGP_ACCURACY_BIN) + " --params " + SGP_SOURCE_DIR +
                          "/config/stereo_ga_pose.yaml --conditions --paired-timing ";
  const CmdResult a = run(acc + "--pairs 2 --condition warm_cast --json");
  ASSERT_EQ(a.status, 0) << a.err;
  const nlohmann::json j = nlohmann::json::parse(a.out);
  EXPECT_EQ(j["condition"], "warm_cast");
  ASSERT_TRUE(j.contains("paired_median_ms") && j.contains("paired_clean_median_ms") && j.contains("ms_vs_clean"))
      << a.out;
  const double row = j["paired_median_ms"].get<double>(), clean = j["paired_clean_median_ms"].get<double>();
  EXPECT_GT(row, 0.0);
  EXPECT_GT(clean, 0.0);
  EXPECT_NEAR(j["ms_vs_clean"].get<double>(), row / clean, 1e-9);
  // The clean row is the reference: no ratio of its own; the text prints the second table.
  const CmdResult c = run(acc + "--pairs 1 --condition clean --json");
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_FALSE(nlohmann::json::parse(c.out).contains("ms_vs_clean")) << c.out;
  const CmdResult t = run(acc + "--pairs 1 --condition warm_cast");
  ASSERT_EQ(t.status, 0) << t.err;
  EXPECT_NE(t.out.find("| warm_cast | "), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("clean row's median ms"), std::string::npos) << t.out;
  // With --save-frames too: the row's pairs are saved and timed from the one measurement.
  const std::string dir = std::filesystem::temp_directory_path() / ("sgp_paired_" + std::to_string(::getpid()));
  const CmdResult s = run(acc + "--pairs 2 --condition warm_cast --json --save-frames " + dir);
  ASSERT_EQ(s.status, 0) << s.err;
  EXPECT_GT(nlohmann::json::parse(s.out).value("ms_vs_clean", 0.0), 0.0) << s.out;
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / "warm_cast" / "right_0001.png"));
  std::filesystem::remove_all(dir);
  const CmdResult bad = run(std::string(SGP_ACCURACY_BIN) + " --pairs 1 --paired-timing");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--paired-timing"), std::string::npos) << bad.err;
}

// calibrate_colors: a camera with a badly wrong white balance, one pair refitted, the written model
// finds the marker in every pair; bad input exits 2 naming it, a marker found nowhere exits 3 saying why.
TEST(CalibrateColors, RefitsAWrongWhiteBalanceAndWritesTheModel)
{
  const std::string dir = std::filesystem::temp_directory_path() / ("sgp_cal_" + std::to_string(::getpid()));
  ASSERT_EQ(run(std::string(SGP_RENDER_BIN) + " --out " + dir + " --count 3 --seed 31 --cast 1.4 1 0.65").status, 0);
  const std::string cal =
      std::string(SGP_CALIBRATE_COLORS_BIN) + " --left-info " + dir + "/left.yaml --right-info " + dir + "/right.yaml ";
  const std::string model = std::string("--model ") + SGP_SOURCE_DIR + "/config/model_4ball.yaml ";
  const auto img = [&](const char* side, int i) { return dir + "/" + side + "_000" + std::to_string(i) + ".png "; };
  const CmdResult r = run(cal + model + "--out " + dir + "/fitted.yaml " + img("left", 0) + img("right", 0));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("found: "), std::string::npos) << r.out;
  // The written model, checked on all three pairs by estimate.
  const CmdResult e = run(std::string(SGP_ESTIMATE_BIN) + " --left-info " + dir + "/left.yaml --right-info " + dir +
                          "/right.yaml --model " + dir + "/fitted.yaml " + img("left", 0) + img("right", 0) +
                          img("left", 1) + img("right", 1) + img("left", 2) + img("right", 2));
  ASSERT_EQ(e.status, 0) << e.err;
  for (const std::string& l : lines(e.out))
  {
    EXPECT_TRUE(nlohmann::json::parse(l)["ok"].get<bool>()) << l;
  }
  // Boxes: a malformed file and a ball the model lacks are named.
  {
    std::ofstream(dir + "/bad_boxes.yaml")
        << "boxes:\n  - {pair: 0, camera: left, sphere: pink_ball, box: [1, 2, 30, 30]}\n";
    std::ofstream(dir + "/far_boxes.yaml")
        << "boxes:\n  - {pair: 5, camera: left, sphere: red_ball, box: [1, 2, 30, 30]}\n";
  }
  const std::string pair0 = img("left", 0) + img("right", 0);
  expectBad(cal + model + "--out " + dir + "/x.yaml --boxes " + dir + "/bad_boxes.yaml " + pair0, "pink_ball", true,
            "calibrate_colors");
  expectBad(cal + model + "--out " + dir + "/x.yaml --boxes " + dir + "/far_boxes.yaml " + pair0, "boxes[0].pair", true,
            "calibrate_colors");
  expectBad(cal + model + "--out " + dir + "/x.yaml " + dir + "/nope.png " + img("right", 0), "nope.png", true,
            "calibrate_colors");
  expectBad(cal + model + "--out " + dir + "/x.yaml " + img("left", 0), "pairs", true, "calibrate_colors");
  expectBad(cal + model + "--out /nonexistent_dir/x.yaml " + pair0, "/nonexistent_dir/x.yaml", false,
            "calibrate_colors");
  // A model of colours the scene does not have: found in no pair, exit 3 and why.
  {
    std::ofstream(dir + "/purple.yaml") << "colors:\n  purple: {hue_deg: [275, 295], min_saturation: 0.5}\n  cyan: "
                                           "{hue_deg: [175, 190], min_saturation: 0.5}\n"
                                           "spheres:\n  - {color: purple, center: [0.06, 0, 0], radius: 0.015}\n"
                                           "  - {color: cyan, center: [-0.03, 0.052, 0], radius: 0.015}\n"
                                           "  - {color: purple, center: [-0.03, -0.052, 0], radius: 0.015}\n";
  }
  expectBad(cal + "--model " + dir + "/purple.yaml --out " + dir + "/x.yaml " + pair0, "found in no pair", true,
            "calibrate_colors", 3);
  std::filesystem::remove_all(dir);
}

TEST(BenchSummary, PrintsTheHeadlineFigures)
{
  // The sanitizer job (SGP_TEST_SHORT) runs the same summary code with a few iterations per case.
  const CmdResult r =
      run(std::string(SGP_BENCH_BIN) + " --summary" + (std::getenv("SGP_TEST_SHORT") ? " --quick" : ""));
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* k :
       {"classify_ms_640x480: ", "fitness_us_per_generation_paper: ", "frame_ms_paper_preset: ", "frame_ms_defaults: ",
        "frame_ms_tracking: ", "fitness_us_per_generation_paper_cpu_reference: ", "frame_ms_cold_random_median: ",
        "dilate_ms_640x480_r12: ", "fitness_us_per_generation_pop4000: ", "refine_ms: ",
        "frame_ms_defaults_hls_ga_csim: ", "frame_ms_tracking_hls_ga_csim: ", "ga_us_per_generation_paper_cpu: ",
        "ga_us_per_generation_paper_hls_ga_csim: ", "transfers_per_frame_hls_ga_csim: "})
  {
    const auto pos = r.out.find(k);
    ASSERT_NE(pos, std::string::npos) << k << "\n" << r.out;
    EXPECT_GT(std::stod(r.out.substr(pos + std::strlen(k))), 0.0) << k;
  }
  // The servo's update: a number where the build has ViSP, nan (said, not left out) where it has not.
  const auto servo = r.out.find("servo_us_per_update: ");
  ASSERT_NE(servo, std::string::npos) << r.out;
#ifdef SGP_HAVE_VISP
  EXPECT_GT(std::stod(r.out.substr(servo + std::strlen("servo_us_per_update: "))), 0.0);
#else
  EXPECT_EQ(r.out.substr(servo + std::strlen("servo_us_per_update: "), 3), "nan");
#endif
  // A whole-GA device moves a cold frame in at most 2 + levels transfers (the first frame's set-up amortized).
  const auto t = r.out.find("transfers_per_frame_hls_ga_csim: ");
  EXPECT_LE(std::stod(r.out.substr(t + std::strlen("transfers_per_frame_hls_ga_csim: "))), 5.5);
  // Every key once: scripts read the summary as a map.
  std::istringstream lines(r.out);
  std::set<std::string> keys;
  for (std::string line; std::getline(lines, line);)
  {
    const std::string key = line.substr(0, line.find(':'));
    EXPECT_TRUE(keys.insert(key).second) << "key printed twice: " << key;
  }
  EXPECT_NE(r.out.find("cpu_simd_level: "), std::string::npos) << r.out;
  const CmdResult bad = run(std::string(SGP_BENCH_BIN) + " --repeat 0");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--repeat"), std::string::npos) << bad.err;
  // The instruction-count probe (scripts/arm64_insn_count.sh): one kernel at a level this CPU has, else exit 2.
  const CmdResult probe = run(std::string(SGP_BENCH_BIN) + " --probe fitness scalar 2");
  EXPECT_EQ(probe.status, 0) << probe.err;
  EXPECT_NE(probe.out.find("probe: fitness scalar, 2 generations"), std::string::npos) << probe.out;
  const CmdResult no_level = run(std::string(SGP_BENCH_BIN) + " --probe classify sse9 1");
  EXPECT_EQ(no_level.status, 2);
  EXPECT_NE(no_level.err.find("'sse9'"), std::string::npos) << no_level.err;
}

TEST(PaperExperiment, PrintsThePapersTablesBesideOurs)
{
  const CmdResult r = run(std::string(SGP_PAPER_EXPERIMENT_BIN) + " --seeds 3");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* k :
       {"0.428175", "701.32", "-0.0238", "paper preset", "default GA settings", "the default estimator"})
  {
    EXPECT_NE(r.out.find(k), std::string::npos) << k << "\n" << r.out;
  }
  // The whole default estimator finds the paper's scene: its error is printed first in mm.
  const auto pos = r.out.find("on the same pair: error ");
  ASSERT_NE(pos, std::string::npos) << r.out;
  EXPECT_LT(std::stod(r.out.substr(pos + std::strlen("on the same pair: error "))), 2.0) << r.out;
  const CmdResult bad = run(std::string(SGP_PAPER_EXPERIMENT_BIN) + " --seeds 0");
  EXPECT_NE(bad.status, 0);
}
