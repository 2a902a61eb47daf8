// A raw stereo bag through a real pipeline (pipeline.test: image_proc debayer + rectify + this nodelet;
// raw.test: this nodelet on image_raw): counts the poses delivered and how many lie within 10 mm / 5 deg of
// ground truth, all in the left camera's optical frame. ~frames: the bag's pairs; ~min_fraction: the bar.
#include <gtest/gtest.h>
#include <ros/ros.h>

#include "ros_test_util.h"
#include "stereo_ga_pose/ros/replay_stats.h"

using namespace stereo_ga_pose;

TEST(Pipeline, RawBagPosesAgainstGroundTruth)
{
  ros::NodeHandle nh, pnh("~");
  const int frames = pnh.param("frames", 45);
  const double min_fraction = pnh.param("min_fraction", 0.95);
  rostest_util::ReplayRecorder replay(nh);
  replay.waitForTheEnd(90.0);
  const ReplayStats& stats = replay.stats;

  const auto s = stats.summarize(10.0, 5.0);
  std::printf("[   INFO   ] %zu poses for %zu frames, %zu within 10 mm / 5 deg, median %.2f mm %.2f deg\n", s.poses,
              s.truth_frames, s.within, s.median_t_mm, s.median_r_deg);
  ASSERT_EQ(s.truth_frames, static_cast<std::size_t>(frames)) << "the whole bag must have been played";
  EXPECT_GE(static_cast<double>(s.within), min_fraction * frames)
      << "delivered and within tolerance; median " << s.median_t_mm << " mm " << s.median_r_deg << " deg";
  EXPECT_EQ(s.matched, s.poses) << "every pose stamp equals an image stamp";
  for (const auto& f : stats.frameIds())
  {
    ASSERT_EQ(f, "stereo_left_optical");
  }
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_pipeline");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
