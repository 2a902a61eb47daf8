// The nodelet's outputs, built from a PoseEstimate alone: pose, pose with covariance, tf, the Estimate
// message, markers and the debug overlay of both cameras (drawn from the estimate's evaluation points).
#pragma once

#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <std_msgs/Header.h>
#include <tf2_ros/transform_broadcaster.h>

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose_estimator.h"

namespace stereo_ga_pose
{
class EstimatePublisher
{
 public:
  EstimatePublisher(ros::NodeHandle& pnh, const ObjectModel& model);

  /// Whether someone watches the debug image (then the estimate should carry its evaluation points).
  bool wantsDebug() const { return debug_pub_.getNumSubscribers() > 0; }
  /// Everything for one frame; pose, covariance and tf only for a valid estimate.
  void publish(const PoseEstimate& e, const std_msgs::Header& header, const std::string& child_frame, bool publish_tf,
               const cv::Mat& left, const cv::Mat& right, PixelOrder order);
  /// The Estimate message of a frame that produced no estimate, with the reason.
  void publishError(const std_msgs::Header& header, const std::string& backend, const std::string& error);

 private:
  void publishDebug(const PoseEstimate& e, const std_msgs::Header& header, const cv::Mat& left, const cv::Mat& right,
                    PixelOrder order);

  const ObjectModel model_;
  std::vector<double> sphere_hue_;
  ros::Publisher pose_pub_, pose_cov_pub_, estimate_pub_, markers_pub_;
  image_transport::Publisher debug_pub_;
  tf2_ros::TransformBroadcaster tf_;
};

}  // namespace stereo_ga_pose
