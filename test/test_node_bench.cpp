// The in-manager bench (NodeBenchNodelet) beside the estimator in one manager: it must reach the estimator
// by pointer, get its poses back, and report what it measured. Rates and latencies are the bench's figures,
// not asserted here beyond "the poses came back".
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_msgs/String.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

TEST(NodeBenchNodelet, ReportsThePosesItGotBack)
{
  ros::NodeHandle nh;
  std::string report;
  ros::Subscriber sub = nh.subscribe<std_msgs::String>("/node_bench/report", 1,
                                                       [&](const std_msgs::StringConstPtr& m) { report = m->data; });
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(90.0);
  while (ros::ok() && report.empty() && ros::WallTime::now() < end)
  {
    ros::spinOnce();
    ros::WallDuration(0.05).sleep();
  }
  ASSERT_FALSE(report.empty()) << "no report on /node_bench/report within 90 s";
  const YAML::Node r = YAML::Load(report);
  ASSERT_FALSE(r["error"]) << report;
  EXPECT_FALSE(r["connected"]) << report;  // present only when the estimator never connected
  EXPECT_TRUE(r["in_process"].as<bool>()) << report;
  EXPECT_EQ(r["sent"].as<int>(), 150) << report;  // 50 Hz for 3 s after the warm-up
  // Poses came back for most frames (the bench's own rate target is far higher than 50 Hz).
  EXPECT_GE(r["received_fraction"].as<double>(), 0.5) << report;
  EXPECT_LE(r["poses"].as<int>(), r["sent"].as<int>()) << report;
  const double median = r["latency_ms_median"].as<double>(), p99 = r["latency_ms_p99"].as<double>();
  EXPECT_TRUE(std::isfinite(median) && median > 0.0) << report;
  EXPECT_GE(p99, median) << report;
  // Frames went by pointer: a message is sent again only once free, so copies stay few (at most the frames
  // the estimator holds at once, per camera and pose).
  EXPECT_LE(r["image_copies"].as<int>(), 120) << report;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_node_bench");
  return RUN_ALL_TESTS();
}
