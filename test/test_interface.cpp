// Node interface (rostest): the standalone node and the nodelet in a manager both publish from remapped
// inputs; ~debug_image is produced only while someone subscribes.
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <std_srvs/Trigger.h>

#include <fstream>
#include <map>
#include <sstream>

#include "ros_test_util.h"
#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/SetColor.h"
#include "stereo_ga_pose/core/object_model.h"

using namespace stereo_ga_pose;
using namespace stereo_ga_pose::rostest_util;

namespace
{
struct Feed
{
  ros::NodeHandle nh;
  Frames frames;
  StereoPublisher pub{nh, "/cam"};
  int k = 0;
  void step()
  {
    const int i = k++ % static_cast<int>(frames.poses.size());
    pub.publish(frames.left[i], frames.right[i], frames.renderer.left(), frames.renderer.right(), ros::Time::now());
  }
  bool spinFeeding(const std::function<bool()>& done, double timeout_s)
  {
    ros::WallTime next = ros::WallTime::now();
    return spinUntil(
        [&]
        {
          if (ros::WallTime::now() >= next)
          {
            step();
            next = ros::WallTime::now() + ros::WallDuration(0.1);
          }
          return done();
        },
        timeout_s);
  }
};

void expectPosesFrom(Feed& feed, const std::string& node)
{
  std::vector<geometry_msgs::PoseStamped> got;
  ros::Subscriber s = feed.nh.subscribe<geometry_msgs::PoseStamped>(
      node + "/pose", 10, [&](const geometry_msgs::PoseStampedConstPtr& m) { got.push_back(*m); });
  ASSERT_TRUE(feed.spinFeeding([&] { return got.size() >= 3; }, 30.0)) << "no poses on " << node << "/pose";
  EXPECT_EQ(got.back().header.frame_id, "cam_left_optical");
  EXPECT_GT(got.back().pose.position.z, 0.3);
}
}  // namespace

TEST(Interface, StandaloneNodePublishes)
{
  Feed feed;
  expectPosesFrom(feed, "/standalone");
}

TEST(Interface, NodeletInManagerPublishes)
{
  Feed feed;
  expectPosesFrom(feed, "/in_manager");
}

TEST(Interface, DebugImageOnlyWithASubscriber)
{
  Feed feed;
  DiagnosticsWatcher diag(feed.nh);
  ASSERT_TRUE(feed.spinFeeding(
      [&]
      {
        const std::string n = diag.value("standalone: pose estimation", "frames processed");
        return !n.empty() && n != "0" && !diag.value("standalone: pose estimation", "debug image").empty();
      },
      30.0));
  EXPECT_EQ(diag.value("standalone: pose estimation", "debug image"), "off") << "no subscriber: no debug image work";
  // The shares of the input the node dropped and of its frames the budget cut are reported (0 for this light
  // feed, whose found marker is tracked well within ga.max_frame_ms).
  EXPECT_EQ(diag.value("standalone: pose estimation", "frames cut by the budget"), "0");
  const std::string dropped = diag.value("standalone: pose estimation", "input dropped (%)");
  ASSERT_FALSE(dropped.empty());
  EXPECT_GE(std::stod(dropped), 0.0);
  EXPECT_LE(std::stod(dropped), 100.0);
  EXPECT_FALSE(diag.value("standalone: pose estimation", "frames cut by the budget (%)").empty());
  int images = 0;
  unsigned width = 0;
  {
    ros::Subscriber s = feed.nh.subscribe<sensor_msgs::Image>("/standalone/debug_image", 2,
                                                              [&](const sensor_msgs::ImageConstPtr& m)
                                                              {
                                                                ++images;
                                                                width = m->width;
                                                              });
    ASSERT_TRUE(feed.spinFeeding([&] { return images >= 2; }, 30.0)) << "no debug image while subscribed";
    EXPECT_EQ(width, static_cast<unsigned>(2 * feed.frames.renderer.left().width))
        << "the overlay shows both cameras side by side";
    diag.clear();
    ASSERT_TRUE(
        feed.spinFeeding([&] { return !diag.value("standalone: pose estimation", "debug image").empty(); }, 10.0));
    EXPECT_EQ(diag.value("standalone: pose estimation", "debug image"), "on");
  }
  diag.clear();
  feed.spinFeeding([] { return false; }, 1.5);  // the node notices the subscriber left
  diag.clear();
  ASSERT_TRUE(
      feed.spinFeeding([&] { return !diag.value("standalone: pose estimation", "debug image").empty(); }, 10.0));
  EXPECT_EQ(diag.value("standalone: pose estimation", "debug image"), "off");
}

// The pose goes out before the overlay is drawn (on its own thread), and ~debug_image_rate (4 Hz here, frames at
// 10 Hz) bounds how many overlays are drawn.
TEST(Interface, ThePoseGoesOutBeforeTheDebugImageAtMostDebugImageRate)
{
  Feed feed;
  std::map<double, ros::WallTime> pose_at, debug_at;
  int estimates = 0;
  ros::Subscriber ps = feed.nh.subscribe<geometry_msgs::PoseStamped>(
      "/standalone/pose", 50,
      [&](const geometry_msgs::PoseStampedConstPtr& m) { pose_at[m->header.stamp.toSec()] = ros::WallTime::now(); });
  ros::Subscriber es = feed.nh.subscribe<stereo_ga_pose::Estimate>(
      "/standalone/estimate", 50, [&](const stereo_ga_pose::EstimateConstPtr&) { ++estimates; });
  ros::Subscriber ds = feed.nh.subscribe<sensor_msgs::Image>(
      "/standalone/debug_image", 50,
      [&](const sensor_msgs::ImageConstPtr& m) { debug_at[m->header.stamp.toSec()] = ros::WallTime::now(); });
  ASSERT_TRUE(feed.spinFeeding([&] { return !debug_at.empty() && !pose_at.empty(); }, 30.0)) << "no debug image";
  pose_at.clear();
  debug_at.clear();
  estimates = 0;
  feed.spinFeeding([] { return false; }, 5.0);
  EXPECT_GE(estimates, 35) << "frames at 10 Hz for 5 s";
  EXPECT_GE(debug_at.size(), 10u) << "~debug_image_rate 4 Hz for 5 s";
  EXPECT_LE(debug_at.size(), 23u) << "~debug_image_rate 4 Hz for 5 s";
  int both = 0, pose_first = 0;
  for (const auto& d : debug_at)
  {
    const auto p = pose_at.find(d.first);
    if (p != pose_at.end())
    {
      ++both;
      pose_first += p->second <= d.second;
    }
  }
  ASSERT_GE(both, 8) << "overlays of frames with a pose";
  EXPECT_GE(pose_first, both - 1) << "the pose must go out before its frame's overlay";
}

// Diagnostics hold the processed rate to ~expected_rate (30 Hz for in_manager: 10 Hz is too slow; the standalone
// node takes the input's own rate), and go stale when the images stop.
TEST(Interface, DiagnosticsHoldTheExpectedRateAndGoStaleWhenImagesStop)
{
  Feed feed;
  DiagnosticsWatcher diag(feed.nh);
  const auto message = [&](const std::string& name)
  {
    const auto* st = diag.find(name);
    return st ? st->message : std::string();
  };
  ASSERT_TRUE(feed.spinFeeding(
      [&]
      {
        return message("in_manager: processed frames rate").find("below the expected 30.0 Hz") != std::string::npos &&
               message("standalone: processed frames rate").find(" Hz") != std::string::npos &&
               message("standalone: processed frames rate").find("measuring") == std::string::npos;
      },
      30.0))
      << "in_manager: '" << message("in_manager: processed frames rate") << "', standalone: '"
      << message("standalone: processed frames rate") << "'";
  const auto* rate = diag.find("standalone: processed frames rate");
  ASSERT_NE(rate, nullptr);
  EXPECT_EQ(rate->level, diagnostic_msgs::DiagnosticStatus::OK) << rate->message;
  EXPECT_EQ(diag.find("in_manager: processed frames rate")->level, diagnostic_msgs::DiagnosticStatus::WARN);

  diag.clear();
  spinUntil([] { return false; }, 3.0);  // no images
  const auto* st = diag.find("standalone: pose estimation");
  ASSERT_NE(st, nullptr) << "diagnostics stopped with the images";
  EXPECT_EQ(st->level, diagnostic_msgs::DiagnosticStatus::WARN) << st->message;
  EXPECT_NE(st->message.find("no images for"), std::string::npos) << st->message;
  EXPECT_NE(message("standalone: processed frames rate").find("no frames for"), std::string::npos)
      << message("standalone: processed frames rate");
}

// ~set_color changes one colour live and refuses bad fields by name; ~calibrate_colors refits every colour to
// the balls at the current valid pose, writes the model to ~colors_file and keeps estimating with it.
TEST(Interface, ColourServices)
{
  Feed feed;
  ASSERT_TRUE(ros::service::waitForService("/standalone/set_color", ros::Duration(20.0)));
  SetColor bad;
  bad.request.name = "magenta";
  ASSERT_TRUE(ros::service::call("/standalone/set_color", bad));
  EXPECT_FALSE(bad.response.success);
  EXPECT_NE(bad.response.message.find("no colour 'magenta'"), std::string::npos) << bad.response.message;
  bad.request.name = "green";
  bad.request.hue_lo_deg = 90;
  bad.request.hue_hi_deg = 400;
  ASSERT_TRUE(ros::service::call("/standalone/set_color", bad));
  EXPECT_FALSE(bad.response.success);
  EXPECT_NE(bad.response.message.find("hue_hi_deg"), std::string::npos) << bad.response.message;

  SetColor green = greenWindow();
  ASSERT_TRUE(ros::service::call("/standalone/set_color", green));
  EXPECT_TRUE(green.response.success) << green.response.message;
  EXPECT_NE(green.response.message.find(kGreenWindowText), std::string::npos) << green.response.message;

  // Calibration needs a valid pose: refused before one, then done on the latest.
  std::vector<geometry_msgs::PoseStamped> got;
  ros::Subscriber sub = feed.nh.subscribe<geometry_msgs::PoseStamped>(
      "/standalone/pose", 10, [&](const geometry_msgs::PoseStampedConstPtr& m) { got.push_back(*m); });
  ASSERT_TRUE(feed.spinFeeding([&] { return got.size() >= 2; }, 30.0)) << "no poses with the changed green";
  std_srvs::Trigger cal;
  ASSERT_TRUE(ros::service::call("/standalone/calibrate_colors", cal));
  EXPECT_TRUE(cal.response.success) << cal.response.message;
  EXPECT_NE(cal.response.message.find("/tmp/sgp_interface_colors.yaml"), std::string::npos) << cal.response.message;
  std::ifstream f("/tmp/sgp_interface_colors.yaml");
  std::stringstream text;
  text << f.rdbuf();
  const ObjectModel fitted = ObjectModel::fromYamlString(text.str(), "/tmp/sgp_interface_colors.yaml");
  ASSERT_EQ(fitted.colors.size(), 4u);
  EXPECT_GT(fitted.colors[1].hue_lo_deg, 85.0f) << "green refitted tighter than the hand-set window";
  // The node keeps publishing with the refitted colours.
  got.clear();
  ASSERT_TRUE(feed.spinFeeding([&] { return got.size() >= 2; }, 30.0)) << "no poses after calibrating";
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_interface");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
