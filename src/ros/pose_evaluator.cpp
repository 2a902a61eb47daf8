// pose_evaluator: listens to a running stereo_ga_pose and /ground_truth/pose during a replay and, once the
// poses stop coming (the bag ended), prints a summary (rate, valid fraction, errors) and exits.
#include <ros/ros.h>

#include <cstdio>

#include "stereo_ga_pose/ros/replay_stats.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "pose_evaluator");
  ros::NodeHandle nh, pnh("~");
  const double idle_s = pnh.param("idle_timeout", 3.0);
  stereo_ga_pose::ReplayStats stats;
  ros::WallTime last = ros::WallTime::now();
  bool started = false;
  const auto touch = [&]
  {
    last = ros::WallTime::now();
    started = true;
  };
  ros::Subscriber gt = nh.subscribe<geometry_msgs::PoseStamped>(
      "/ground_truth/pose", 100, [&](const geometry_msgs::PoseStampedConstPtr& m) { stats.addGroundTruth(*m); });
  ros::Subscriber pose = nh.subscribe<geometry_msgs::PoseStamped>("pose", 100,
                                                                  [&](const geometry_msgs::PoseStampedConstPtr& m)
                                                                  {
                                                                    stats.addPose(*m);
                                                                    touch();
                                                                  });
  ros::Subscriber cov = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
      "pose_with_covariance", 100,
      [&](const geometry_msgs::PoseWithCovarianceStampedConstPtr& m) { stats.addPoseWithCovariance(*m); });
  ros::Subscriber est = nh.subscribe<stereo_ga_pose::Estimate>("estimate", 100,
                                                               [&](const stereo_ga_pose::EstimateConstPtr& m)
                                                               {
                                                                 stats.addEstimate(*m);
                                                                 touch();
                                                               });
  const ros::WallTime t0 = ros::WallTime::now();
  while (ros::ok())
  {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
    const double idle = (ros::WallTime::now() - last).toSec();
    if ((started && idle > idle_s) || (!started && (ros::WallTime::now() - t0).toSec() > 30.0))
    {
      break;
    }
  }
  const auto s = stats.summarize(5.0, 3.0);
  std::printf("\n=== stereo_ga_pose replay summary ===\n");
  std::printf("stereo pairs in bag (ground truth): %zu\n", s.truth_frames);
  std::printf("estimates: %zu, valid: %zu (%.1f %%), poses published: %zu\n", s.estimates, s.valid,
              s.estimates ? 100.0 * s.valid / s.estimates : 0.0, s.poses);
  std::printf("pose rate (bag time): %.1f Hz\n", s.rate_hz);
  std::printf("error vs ground truth: median %.2f mm / %.2f deg, max %.2f mm / %.2f deg\n", s.median_t_mm,
              s.median_r_deg, s.max_t_mm, s.max_r_deg);
  std::printf("within 5 mm and 3 deg: %zu of %zu frames (%.1f %%)\n", s.within, s.truth_frames,
              s.truth_frames ? 100.0 * s.within / s.truth_frames : 0.0);
  std::printf("compute time per frame: median %.2f ms\n", s.median_compute_ms);
  std::printf(
      "covariance (NEES over %zu poses; consistent: mean 3, 5 %% above the 95 %% bound): position mean %.2f, "
      "%.0f %% above; rotation mean %.2f, %.0f %% above\n",
      s.nees_frames, s.nees_position_mean, 100 * s.nees_position_above95, s.nees_rotation_mean,
      100 * s.nees_rotation_above95);
  std::fflush(stdout);
  return s.poses > 0 ? 0 : 1;
}
