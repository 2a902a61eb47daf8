// Restart after dynamic_reconfigure (rostest): live changes land where a restart reads them, the respawned
// nodelet estimates again, and `rosparam dump` of the node feeds `estimate --params`.
#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "ros_test_util.h"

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

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_restart");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
