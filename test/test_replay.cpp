// Bag replay through the nodelet (rostest): poses for >= 90 % of frames within 5 mm and 3 deg of ground
// truth, stamps equal to the image stamps, frame ids from the images, and tf from the left optical frame to
// the marker.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <tf2_ros/transform_listener.h>

#include <cstdio>

#include "ros_test_util.h"
#include "stereo_ga_pose/ros/replay_stats.h"

using namespace stereo_ga_pose;

TEST(Replay, SampleBagThroughTheNodelet)
{
  ros::NodeHandle nh;
  tf2_ros::Buffer tf_buffer(ros::Duration(30.0));
  tf2_ros::TransformListener tf_listener(tf_buffer);
  rostest_util::ReplayRecorder replay(nh);
  // The bag (3 s) starts after a short delay; wait for poses to begin, then for them to stop.
  replay.waitForTheEnd(60.0);
  const ReplayStats& stats = replay.stats;
  const std::vector<ros::Time>& pose_stamps = replay.pose_stamps;

  const auto s = stats.summarize(5.0, 3.0);
  ASSERT_EQ(s.truth_frames, 90u) << "the whole bag must have been played";
  EXPECT_GE(s.within, 81u) << "poses within 5 mm and 3 deg for >= 90 % of frames; median " << s.median_t_mm << " mm "
                           << s.median_r_deg << " deg";
  EXPECT_EQ(s.matched, s.poses) << "every pose stamp equals an image stamp";
  EXPECT_LT(s.median_t_mm, 3.0);
  std::printf(
      "sample bag: %zu poses with covariance, position NEES mean %.2f (%.0f %% above the 95 %% bound), "
      "rotation NEES mean %.2f (%.0f %% above)\n",
      s.nees_frames, s.nees_position_mean, 100 * s.nees_position_above95, s.nees_rotation_mean,
      100 * s.nees_rotation_above95);
  EXPECT_GE(s.nees_frames, 81u) << "every valid pose also comes with its covariance";
  // A consistent covariance gives 3 (docs/accuracy.md has the bag's figure). The band leaves room for replay
  // timing (which frames track) without letting an over-confident model (a mean of 15 or more) pass.
  EXPECT_GT(s.nees_position_mean, 1.5);
  EXPECT_LT(s.nees_position_mean, 6.0);
  for (const auto& f : stats.frameIds())
  {
    ASSERT_EQ(f, "stereo_left_optical");
  }
  ASSERT_FALSE(pose_stamps.empty());
  const ros::Time probe = pose_stamps[pose_stamps.size() / 2];
  std::string err;
  ASSERT_TRUE(tf_buffer.canTransform("stereo_left_optical", "marker", probe, &err)) << err;
  const auto tf = tf_buffer.lookupTransform("stereo_left_optical", "marker", probe);
  EXPECT_GT(tf.transform.translation.z, 0.3);
  EXPECT_EQ(tf.child_frame_id, "marker");
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_replay");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
