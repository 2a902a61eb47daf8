// Restart after dynamic_reconfigure (rostest): live changes land where a restart reads them, the respawned
// nodelet estimates again, and `rosparam dump` of the node feeds `estimate --params`.
#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <std_srvs/Trigger.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "ros_test_util.h"
#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/SetColor.h"
#include "stereo_ga_pose/core/object_model.h"

using namespace stereo_ga_pose;
using namespace stereo_ga_pose::rostest_util;

namespace
{
const std::string kNode = "/restartee";

struct Feed
{
  ros::NodeHandle nh;
  Frames frames{2};
  StereoPublisher pub{nh, "/rs"};
  int k = 0;
  int poses = 0;
  ros::Subscriber sub = nh.subscribe<geometry_msgs::PoseStamped>(
      kNode + "/pose", 10, [this](const geometry_msgs::PoseStampedConstPtr&) { ++poses; });
  bool feedUntil(const std::function<bool()>& done, double timeout_s)
  {
    ros::WallTime next = ros::WallTime::now();
    return spinUntil(
        [&]
        {
          if (ros::WallTime::now() >= next)
          {
            const int i = k++ % 2;
            pub.publish(frames.left[i], frames.right[i], frames.renderer.left(), frames.renderer.right(),
                        ros::Time::now());
            next = ros::WallTime::now() + ros::WallDuration(0.1);
          }
          return done();
        },
        timeout_s);
  }
  bool posesFlow(double timeout_s)
  {
    poses = 0;
    return feedUntil([&] { return poses >= 3; }, timeout_s);
  }
};

std::string run(const std::string& cmd, int* rc)
{
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (p && std::fgets(buf, sizeof buf, p))
  {
    out += buf;
  }
  *rc = p ? WEXITSTATUS(::pclose(p)) : -1;
  return out;
}

bool reconfigure(int population, bool tracking, bool refine)
{
  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::IntParameter ip;
  ip.name = "ga_population";
  ip.value = population;
  srv.request.config.ints.push_back(ip);
  dynamic_reconfigure::BoolParameter bp;
  bp.name = "tracking_enabled";
  bp.value = tracking;
  srv.request.config.bools.push_back(bp);
  bp.name = "refine_enabled";
  bp.value = refine;
  srv.request.config.bools.push_back(bp);
  return ros::service::waitForService(kNode + "/set_parameters", 20000) &&
         ros::service::call(kNode + "/set_parameters", srv);
}
}  // namespace

TEST(Restart, ALiveChangeSurvivesARespawnAndTheNodeStillEstimates)
{
  Feed feed;
  ASSERT_TRUE(spinUntil([&] { return feed.pub.connected(); }, 30.0));
  ASSERT_TRUE(feed.posesFlow(30.0)) << "no poses before the change";
  ASSERT_TRUE(reconfigure(80, true, false));
  // Written where a restart reads it; the YAML maps stay maps.
  int population = 0;
  bool tracking = false, refine = true;
  ASSERT_TRUE(
      spinUntil([&] { return feed.nh.getParam(kNode + "/ga/population", population) && population == 80; }, 10.0))
      << "ga/population is " << population;
  EXPECT_TRUE(feed.nh.getParam(kNode + "/tracking/enabled", tracking) && tracking);
  EXPECT_TRUE(feed.nh.getParam(kNode + "/refine/enabled", refine) && !refine);
  XmlRpc::XmlRpcValue map;
  ASSERT_TRUE(feed.nh.getParam(kNode + "/tracking", map));
  EXPECT_EQ(map.getType(), XmlRpc::XmlRpcValue::TypeStruct) << "~tracking must stay a map";
  ASSERT_TRUE(feed.posesFlow(30.0)) << "no poses after the change";

  // Kill it; roslaunch respawns it on the same parameter server. A stale reconfigure mirror must not win: the
  // restart reads ~ga/population and republishes it to dynamic_reconfigure.
  feed.nh.setParam(kNode + "/ga_population", 50);
  int rc = 0;
  const std::string out = run("rosnode kill " + kNode, &rc);
  ASSERT_EQ(rc, 0) << out;
  ASSERT_TRUE(feed.feedUntil(
      [&]
      {
        int mirror = 0;
        return feed.nh.getParam(kNode + "/ga_population", mirror) && mirror == 80;
      },
      60.0))
      << "the respawned node did not take ga/population = 80";
  EXPECT_TRUE(feed.posesFlow(60.0)) << "the respawned node does not estimate";
}

TEST(Restart, RosparamDumpOfTheNodeIsAnEstimateParamsFile)
{
  Feed feed;
  ASSERT_TRUE(feed.posesFlow(60.0));
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "sgp_dump_test";
  std::filesystem::create_directories(dir);
  const std::string dump = (dir / "dump.yaml").string();
  int rc = 0;
  std::string out = run("rosparam dump " + dump + " " + kNode, &rc);
  ASSERT_EQ(rc, 0) << out;
  std::ofstream(dir / "left.yaml") << feed.frames.renderer.left().toYamlString();
  std::ofstream(dir / "right.yaml") << feed.frames.renderer.right().toYamlString();
  cv::imwrite((dir / "l.png").string(), feed.frames.left[0]);
  cv::imwrite((dir / "r.png").string(), feed.frames.right[0]);
  out =
      run(std::string(SGP_ESTIMATE_BIN) + " --params " + dump + " --left-info " + (dir / "left.yaml").string() +
              " --right-info " + (dir / "right.yaml").string() + " --model " + ros::package::getPath("stereo_ga_pose") +
              "/config/model_4ball.yaml " + (dir / "l.png").string() + " " + (dir / "r.png").string(),
          &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("\"ok\":true"), std::string::npos) << out;
}

// A refused field keeps its value in force, the other fields of the same update still apply, the reply says what is
// in force (so the client's next full update is not refused again) and diagnostics report it.
TEST(Restart, ARefusedFieldKeepsItsValueAndTheOthersApply)
{
  Feed feed;
  DiagnosticsWatcher diag(feed.nh);
  ASSERT_TRUE(spinUntil([&] { return feed.pub.connected(); }, 30.0));
  ASSERT_TRUE(feed.posesFlow(60.0));
  int generations_before = 0;
  ASSERT_TRUE(feed.nh.getParam(kNode + "/ga/generations", generations_before));
  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::IntParameter ip;
  ip.name = "ga_generations";
  ip.value = 1;  // fewer than one per coarse search level: refused
  srv.request.config.ints.push_back(ip);
  dynamic_reconfigure::DoubleParameter dp;
  dp.name = "min_fitness";
  dp.value = 0.3;
  srv.request.config.doubles.push_back(dp);
  ASSERT_TRUE(ros::service::call(kNode + "/set_parameters", srv));
  const auto replied = [&](const std::string& name) -> double
  {
    for (const auto& i : srv.response.config.ints)
    {
      if (i.name == name)
      {
        return i.value;
      }
    }
    for (const auto& d : srv.response.config.doubles)
    {
      if (d.name == name)
      {
        return d.value;
      }
    }
    return std::nan("");
  };
  EXPECT_EQ(replied("ga_generations"), generations_before) << "the reply must carry the value in force";
  EXPECT_DOUBLE_EQ(replied("min_fitness"), 0.3) << "the other field of the update was dropped";
  int generations = 0;
  double min_fitness = 0.0;
  EXPECT_TRUE(feed.nh.getParam(kNode + "/ga/generations", generations));
  EXPECT_EQ(generations, generations_before);
  EXPECT_TRUE(
      spinUntil([&] { return feed.nh.getParam(kNode + "/min_fitness", min_fitness) && min_fitness == 0.3; }, 5.0));
  EXPECT_TRUE(feed.feedUntil(
      [&]
      {
        const auto* st = diag.find(kNode.substr(1) + ": pose estimation");
        return st && st->message.find("reconfigure refused") != std::string::npos &&
               st->message.find("ga.generations") != std::string::npos;
      },
      10.0))
      << "diagnostics do not report the refused field";
  // The next update (the whole configuration, as rqt_reconfigure sends it) is not refused.
  dynamic_reconfigure::Reconfigure next;
  dp.value = 0.32;
  next.request.config = srv.response.config;
  for (auto& d : next.request.config.doubles)
  {
    if (d.name == "min_fitness")
    {
      d.value = 0.32;
    }
  }
  ASSERT_TRUE(ros::service::call(kNode + "/set_parameters", next));
  for (const auto& d : next.response.config.doubles)
  {
    if (d.name == "min_fitness")
    {
      EXPECT_DOUBLE_EQ(d.value, 0.32);
    }
  }
}

namespace
{
bool setParameters(const std::vector<std::pair<std::string, int>>& ints,
                   const std::vector<std::pair<std::string, double>>& doubles)
{
  dynamic_reconfigure::Reconfigure srv;
  for (const auto& i : ints)
  {
    dynamic_reconfigure::IntParameter p;
    p.name = i.first;
    p.value = i.second;
    srv.request.config.ints.push_back(p);
  }
  for (const auto& d : doubles)
  {
    dynamic_reconfigure::DoubleParameter p;
    p.name = d.first;
    p.value = d.second;
    srv.request.config.doubles.push_back(p);
  }
  return ros::service::call(kNode + "/set_parameters", srv);
}

// ~set_color with a name the model lacks: refused, and the reply lists the colours in force. Its wall time, ms.
std::string coloursInForce(double* ms = nullptr)
{
  SetColor srv;
  srv.request.name = "no_such_colour";
  const ros::WallTime t0 = ros::WallTime::now();
  if (!ros::service::call(kNode + "/set_color", srv))
  {
    return "";
  }
  if (ms)
  {
    *ms = (ros::WallTime::now() - t0).toSec() * 1000.0;
  }
  return srv.response.message;
}
}  // namespace

// The largest population and generation count the schema allows: every frame still ends at the frame budget (plus
// a generation), the services answer and diagnostics keep coming. (Before, the first attempt ignored the budget and
// the node froze for minutes.) The bounds here only catch a freeze; the figures are docs/reliability.md's.
TEST(Restart, TheLargestAllowedSearchStillEndsEachFrameAtTheBudget)
{
  Feed feed;
  DiagnosticsWatcher diag(feed.nh);
  ASSERT_TRUE(spinUntil([&] { return feed.pub.connected(); }, 30.0));
  ASSERT_TRUE(feed.posesFlow(60.0));
  int population = 0, generations = 0;
  double budget = 0.0;
  ASSERT_TRUE(feed.nh.getParam(kNode + "/ga/population", population));
  ASSERT_TRUE(feed.nh.getParam(kNode + "/ga/generations", generations));
  ASSERT_TRUE(feed.nh.getParam(kNode + "/ga/max_frame_ms", budget));
  ASSERT_TRUE(setParameters({{"ga_population", 20000}, {"ga_generations", 10000}}, {{"ga_max_frame_ms", 15.0}}));
  std::vector<double> compute_ms, service_ms;
  ros::Subscriber es = feed.nh.subscribe<stereo_ga_pose::Estimate>(kNode + "/estimate", 50,
                                                                   [&](const stereo_ga_pose::EstimateConstPtr& e)
                                                                   {
                                                                     if (e->error.empty())
                                                                     {
                                                                       compute_ms.push_back(e->compute_ms);
                                                                     }
                                                                   });
  ros::WallTime next_call = ros::WallTime::now();
  feed.feedUntil(
      [&]
      {
        if (ros::WallTime::now() >= next_call)
        {
          double ms = 0.0;
          EXPECT_NE(coloursInForce(&ms), "") << "~set_color did not answer";
          service_ms.push_back(ms);
          next_call = ros::WallTime::now() + ros::WallDuration(0.3);
        }
        return false;
      },
      4.0);
  diag.clear();
  feed.feedUntil([&] { return diag.find(kNode.substr(1) + ": pose estimation") != nullptr; }, 3.0);
  EXPECT_NE(diag.find(kNode.substr(1) + ": pose estimation"), nullptr) << "diagnostics stopped";
  ASSERT_GE(compute_ms.size(), 10u) << "frames stopped coming";
  const double worst = *std::max_element(compute_ms.begin(), compute_ms.end());
  const double worst_call = *std::max_element(service_ms.begin(), service_ms.end());
  std::printf(
      "population 20000, 10000 generations, budget 15 ms: %zu frames, worst %.1f ms; ~set_color worst "
      "%.1f ms over %zu calls\n",
      compute_ms.size(), worst, worst_call, service_ms.size());
  EXPECT_LT(worst, 500.0) << "a frame ran far past the 15 ms budget";
  EXPECT_LT(worst_call, 1000.0) << "~set_color waited on the estimator";
  ASSERT_TRUE(
      setParameters({{"ga_population", population}, {"ga_generations", generations}}, {{"ga_max_frame_ms", budget}}));
}

// Colours changed live and kept with ~save_colors are written to ~colors_file, which the respawned node loads.
TEST(Restart, SavedColoursSurviveARespawn)
{
  const std::string file = "/tmp/sgp_restart_colors.yaml";
  Feed feed;
  ASSERT_TRUE(spinUntil([&] { return feed.pub.connected(); }, 30.0));
  ASSERT_TRUE(feed.posesFlow(60.0));
  SetColor green = greenWindow();
  ASSERT_TRUE(ros::service::call(kNode + "/set_color", green));
  ASSERT_TRUE(green.response.success) << green.response.message;
  const std::string want = kGreenWindowText;
  EXPECT_NE(coloursInForce().find(want), std::string::npos);
  std_srvs::Trigger save;
  ASSERT_TRUE(ros::service::call(kNode + "/save_colors", save));
  ASSERT_TRUE(save.response.success) << save.response.message;
  EXPECT_NE(save.response.message.find(file), std::string::npos) << save.response.message;
  EXPECT_NE(save.response.message.find("loaded at start"), std::string::npos) << save.response.message;
  std::ifstream in(file);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first.rfind(ObjectModel::kSavedModelHeader, 0), 0u) << first;

  int rc = 0;
  const std::string out = run("rosnode kill " + kNode, &rc);
  ASSERT_EQ(rc, 0) << out;
  std::string said;
  ASSERT_TRUE(feed.feedUntil(
      [&]
      {
        said = coloursInForce();
        return said.find("green: hue") != std::string::npos && feed.poses > 0;
      },
      60.0))
      << "no answer from the respawned node";
  EXPECT_NE(said.find(want), std::string::npos) << "the respawned node lost the saved colours: " << said;
  EXPECT_TRUE(feed.posesFlow(60.0)) << "the respawned node does not estimate with the saved colours";
  std::remove(file.c_str());
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_restart");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
