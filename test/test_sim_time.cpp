// Diagnostics on simulated time (rostest, use_sim_time): the test drives /clock, 0.1 s a frame, and jumps it back
// 20 s twice, as a looped bag does. The rate must never read negative or absurd, and the frames stamped before a
// jump must not turn the stamp check to ERROR ("too far in future"); the jumps are counted.
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <gtest/gtest.h>
#include <rosgraph_msgs/Clock.h>

#include <cstdlib>
#include <string>

#include "ros_test_util.h"

using namespace stereo_ga_pose;
using namespace stereo_ga_pose::rostest_util;

TEST(SimTime, DiagnosticsStayTrueWhenTheClockJumpsBack)
{
  ros::NodeHandle nh;
  ros::Publisher clock = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
  Frames frames{2};
  StereoPublisher pub{nh, "/simt"};
  DiagnosticsWatcher diag(nh);
  double worst_rate = 0.0, lowest_rate = 0.0;
  int stamp_errors = 0, rate_reports = 0;
  ros::Subscriber watch = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 50,
      [&](const diagnostic_msgs::DiagnosticArrayConstPtr& a)
      {
        for (const auto& s : a->status)
        {
          if (s.name == "simt: processed frames rate")
          {
            for (const auto& kv : s.values)
            {
              if (kv.key == "processed rate (Hz)")
              {
                const double hz = std::atof(kv.value.c_str());
                worst_rate = std::max(worst_rate, hz);
                lowest_rate = std::min(lowest_rate, hz);
                ++rate_reports;
              }
            }
          }
          if (s.name == "simt: image stamp delay" && s.level == diagnostic_msgs::DiagnosticStatus::ERROR)
          {
            ++stamp_errors;
          }
        }
      });
  double sim = 1000.0;
  rosgraph_msgs::Clock c;
  const auto tick = [&]
  {
    c.clock = ros::Time(sim);
    clock.publish(c);
  };
  tick();
  ASSERT_TRUE(spinUntil([&] { return pub.connected() && clock.getNumSubscribers() > 0; }, 30.0));
  ros::WallTime next = ros::WallTime::now();
  int k = 0, jumps = 0;
  ASSERT_FALSE(spinUntil(
      [&]
      {
        if (ros::WallTime::now() >= next)
        {
          sim += 0.1;
          if (++k % 60 == 0 && jumps < 2)
          {
            sim -= 20.0;  // the bag starts over
            ++jumps;
          }
          tick();
          const int i = k % 2;
          pub.publish(frames.left[i], frames.right[i], frames.renderer.left(), frames.renderer.right(), ros::Time(sim));
          next = ros::WallTime::now() + ros::WallDuration(0.1);
        }
        return false;
      },
      20.0));
  EXPECT_EQ(jumps, 2);
  EXPECT_GE(rate_reports, 20) << "diagnostics stopped";
  EXPECT_GE(lowest_rate, 0.0) << "a negative processed rate";
  EXPECT_LE(worst_rate, 20.0) << "frames at 10 Hz read as a rate of " << worst_rate << " Hz";
  EXPECT_EQ(stamp_errors, 0) << "frames stamped before a jump back were called too far in the future";
  EXPECT_EQ(diag.value("simt: pose estimation", "ROS time jumps back"), "2");
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_sim_time");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
