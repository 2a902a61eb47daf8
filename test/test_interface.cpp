// Node interface (rostest): the standalone node and the nodelet in a manager both publish from remapped
// inputs; ~debug_image is produced only while someone subscribes.
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>

#include "ros_test_util.h"
#include "stereo_ga_pose/Estimate.h"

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

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_interface");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
