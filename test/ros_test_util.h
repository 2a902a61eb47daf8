// Helpers of the rostest nodes: rendered stereo frames as ROS messages, a publisher of the four stereo
// topics, and waiting for conditions while spinning.
#pragma once

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <functional>
#include <map>
#include <string>

#include "stereo_ga_pose/SetColor.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/render/stereo_renderer.h"
#include "stereo_ga_pose/ros/conversions.h"
#include "stereo_ga_pose/ros/replay_stats.h"

namespace stereo_ga_pose
{
namespace rostest_util
{
/// A few rendered frames of the default marker and their ground truth.
struct Frames
{
  ObjectModel model = ObjectModel::loadFile(ros::package::getPath("stereo_ga_pose") + "/config/model_4ball.yaml");
  StereoRenderer renderer{model, RenderOptions()};
  std::vector<Pose> poses;
  std::vector<cv::Mat> left, right;
  explicit Frames(int n = 3)
  {
    poses = renderer.movingSequence(n, 30.0, 9);
    for (int i = 0; i < n; ++i)
    {
      cv::Mat l, r;
      renderer.render(poses[i], SceneExtras(), i, &l, &r);
      left.push_back(l);
      right.push_back(r);
    }
  }
};

/// Publishes the four stereo topics under `ns` (left/<image>, left/camera_info, right/...); `image` is
/// image_rect_color, or image_raw for a node with input raw.
class StereoPublisher
{
 public:
  StereoPublisher(ros::NodeHandle& nh, const std::string& ns, const std::string& image = "image_rect_color")
  {
    li_ = nh.advertise<sensor_msgs::Image>(ns + "/left/" + image, 2);
    ri_ = nh.advertise<sensor_msgs::Image>(ns + "/right/" + image, 2);
    lc_ = nh.advertise<sensor_msgs::CameraInfo>(ns + "/left/camera_info", 2);
    rc_ = nh.advertise<sensor_msgs::CameraInfo>(ns + "/right/camera_info", 2);
  }
  /// Publishes one pair; `edit` may change the messages first (bad-input cases).
  void publish(const cv::Mat& l, const cv::Mat& r, const CameraCalibration& cl, const CameraCalibration& cr,
               ros::Time stamp,
               const std::function<void(sensor_msgs::Image&, sensor_msgs::CameraInfo&, sensor_msgs::Image&,
                                        sensor_msgs::CameraInfo&)>& edit = nullptr)
  {
    std_msgs::Header h;
    h.stamp = stamp;
    h.frame_id = "cam_left_optical";
    sensor_msgs::Image lm = *cv_bridge::CvImage(h, "bgr8", l).toImageMsg();
    sensor_msgs::Image rm = *cv_bridge::CvImage(h, "bgr8", r).toImageMsg();
    sensor_msgs::CameraInfo lci = ros_conversions::toCameraInfo(cl), rci = ros_conversions::toCameraInfo(cr);
    lci.header = h;
    rci.header = h;
    if (edit)
    {
      edit(lm, lci, rm, rci);
    }
    li_.publish(lm);
    lc_.publish(lci);
    ri_.publish(rm);
    rc_.publish(rci);
  }
  bool connected() const
  {
    return li_.getNumSubscribers() > 0 && ri_.getNumSubscribers() > 0 && lc_.getNumSubscribers() > 0 &&
           rc_.getNumSubscribers() > 0;
  }

 private:
  ros::Publisher li_, ri_, lc_, rc_;
};

/// Spins until `done` holds or `timeout_s` passes (wall time); returns `done()`.
inline bool spinUntil(const std::function<bool()>& done, double timeout_s)
{
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < end)
  {
    ros::spinOnce();
    if (done())
    {
      return true;
    }
    ros::WallDuration(0.01).sleep();
  }
  return done();
}

/// The latest diagnostic status per name, from /diagnostics.
class DiagnosticsWatcher
{
 public:
  explicit DiagnosticsWatcher(ros::NodeHandle& nh)
  {
    sub_ = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 20,
                                                          [this](const diagnostic_msgs::DiagnosticArrayConstPtr& a)
                                                          {
                                                            for (const auto& s : a->status)
                                                            {
                                                              latest_[s.name] = s;
                                                            }
                                                          });
  }
  /// The status whose name contains `node` (e.g. "/stereo_ga_pose: pose estimation"), or null.
  const diagnostic_msgs::DiagnosticStatus* find(const std::string& node) const
  {
    for (const auto& kv : latest_)
    {
      if (kv.first.find(node) != std::string::npos)
      {
        return &kv.second;
      }
    }
    return nullptr;
  }
  std::string value(const std::string& node, const std::string& key) const
  {
    const auto* s = find(node);
    if (s)
    {
      for (const auto& kv : s->values)
      {
        if (kv.key == key)
        {
          return kv.value;
        }
      }
    }
    return "";
  }
  void clear() { latest_.clear(); }

 private:
  ros::Subscriber sub_;
  std::map<std::string, diagnostic_msgs::DiagnosticStatus> latest_;
};

/// A bag replay as the tests see it: /ground_truth/pose, the node's pose and estimate, into ReplayStats.
struct ReplayRecorder
{
  ReplayStats stats;
  std::vector<ros::Time> pose_stamps;
  ros::WallTime last_msg = ros::WallTime::now();
  bool started = false;
  ros::Subscriber gt, pose, est, cov;

  explicit ReplayRecorder(ros::NodeHandle& nh)
  {
    gt = nh.subscribe<geometry_msgs::PoseStamped>(
        "/ground_truth/pose", 200, [this](const geometry_msgs::PoseStampedConstPtr& m) { stats.addGroundTruth(*m); });
    pose = nh.subscribe<geometry_msgs::PoseStamped>("/stereo_ga_pose/pose", 200,
                                                    [this](const geometry_msgs::PoseStampedConstPtr& m)
                                                    {
                                                      stats.addPose(*m);
                                                      pose_stamps.push_back(m->header.stamp);
                                                      last_msg = ros::WallTime::now();
                                                      started = true;
                                                    });
    est = nh.subscribe<stereo_ga_pose::Estimate>(
        "/stereo_ga_pose/estimate", 200, [this](const stereo_ga_pose::EstimateConstPtr& m) { stats.addEstimate(*m); });
    cov = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
        "/stereo_ga_pose/pose_with_covariance", 200,
        [this](const geometry_msgs::PoseWithCovarianceStampedConstPtr& m) { stats.addPoseWithCovariance(*m); });
  }
  /// Waits for poses to begin (the bag starts after a delay), then for them to stop for `quiet_s`.
  void waitForTheEnd(double timeout_s, double quiet_s = 3.0)
  {
    spinUntil([&] { return started && (ros::WallTime::now() - last_msg).toSec() > quiet_s; }, timeout_s);
  }
};

/// A ~set_color request that widens green to 85-155 degrees, S >= 0.4, V >= 0.1 (still finds the default marker);
/// the node then reports it as kGreenWindowText.
inline SetColor greenWindow()
{
  SetColor green;
  green.request.name = "green";
  green.request.hue_lo_deg = 85;
  green.request.hue_hi_deg = 155;
  green.request.min_saturation = 0.4f;
  green.request.min_value = 0.1f;
  return green;
}
constexpr char kGreenWindowText[] = "green: hue [85.0, 155.0] S >= 0.40 V >= 0.10";

}  // namespace rostest_util
}  // namespace stereo_ga_pose
