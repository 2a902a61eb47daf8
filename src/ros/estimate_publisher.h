// The nodelet's outputs, built from a PoseEstimate alone: pose, pose with covariance, tf, the Estimate
// message, markers and the debug overlay of both cameras (drawn from the estimate's evaluation points).
// The pose goes out first; the overlay is drawn and published on its own thread, off the frame's path, at most
// ~debug_image_rate times a second, so watching it never delays a pose.
#pragma once

#include <geometry_msgs/Pose.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Header.h>
#include <tf2_ros/transform_broadcaster.h>

#include <condition_variable>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <thread>
#include <vector>

#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose_estimator.h"

namespace stereo_ga_pose
{
/// The images of one frame for the debug overlay: the messages are kept (not copied) until it is drawn.
struct DebugFrame
{
  sensor_msgs::ImageConstPtr left_msg, right_msg;
  cv::Mat left, right;  // views of the messages' data
  PixelOrder order = PixelOrder::BGR;
};

class EstimatePublisher
{
 public:
  /// `debug_rate_hz`: the most debug images a second (0: one per frame, as fast as the drawing thread goes).
  EstimatePublisher(ros::NodeHandle& pnh, const ObjectModel& model, double debug_rate_hz);
  ~EstimatePublisher();

  /// Whether this frame should carry evaluation points for the debug image: someone watches it, the drawing thread
  /// is idle and ~debug_image_rate allows another now.
  bool debugDue();
  /// Whether someone watches the debug image.
  bool debugWatched() const { return debug_pub_.getNumSubscribers() > 0; }
  /// Everything for one frame; pose, covariance and tf only for a valid estimate. With `debug` (a frame debugDue()
  /// chose), the overlay is handed to the drawing thread after everything else is out.
  void publish(const PoseEstimate& e, const std_msgs::Header& header, const std::string& child_frame, bool publish_tf,
               const DebugFrame* debug);
  /// The Estimate message of a frame that produced no estimate, with the reason.
  void publishError(const std_msgs::Header& header, const std::string& backend, const std::string& error);

 private:
  struct DebugJob
  {
    PoseEstimate estimate;
    std_msgs::Header header;
    DebugFrame frame;
  };
  void publishPose(const PoseEstimate& e, const geometry_msgs::Pose& pose, const std_msgs::Header& header,
                   const std::string& child_frame, bool publish_tf);
  void drawLoop();
  void publishDebug(const DebugJob& job);

  const ObjectModel model_;
  std::vector<double> sphere_hue_;
  ros::Publisher pose_pub_, pose_cov_pub_, estimate_pub_, markers_pub_;
  image_transport::Publisher debug_pub_;
  tf2_ros::TransformBroadcaster tf_;

  double debug_period_s_;
  ros::WallTime last_debug_;
  std::mutex debug_mutex_;
  std::condition_variable debug_cv_;
  std::unique_ptr<DebugJob> debug_job_;  // the frame waiting to be drawn (at most one)
  bool drawing_ = false, stop_ = false;
  std::thread drawer_;
};

}  // namespace stereo_ga_pose
