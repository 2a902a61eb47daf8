// The node's four input topics, synchronized: left and right image (through image_transport) and camera_info,
// with the queue length, TCP_NODELAY and ExactTime or ApproximateTime the node's parameters choose.
#pragma once

#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <functional>
#include <memory>
#include <string>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
class StereoSubscription
{
 public:
  using Callback = boost::function<void(const sensor_msgs::ImageConstPtr&, const sensor_msgs::CameraInfoConstPtr&,
                                        const sensor_msgs::ImageConstPtr&, const sensor_msgs::CameraInfoConstPtr&)>;
  struct Options
  {
    std::string image = "image_rect_color";  // the image topic under left/ and right/
    std::string image_transport = "raw";     // "compressed" falls back to sgp_compressed when not installed
    int queue_size = 10;
    bool tcp_nodelay = true;
    bool approximate_sync = false;
  };

  /// Subscribes at once. `synced` gets each synchronized set; `arrived` each image as it comes (0 left, 1 right),
  /// before synchronization, for the node's input counts.
  StereoSubscription(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name, const Options& options,
                     Callback synced, std::function<void(int cam)> arrived);
  /// Unsubscribes first, so that no callback runs into a half-destroyed owner.
  ~StereoSubscription();

  /// The resolved topic behind an input (both images' for Input::Unknown), for error messages.
  std::string topic(Input input) const;

 private:
  using Image = sensor_msgs::Image;
  using CameraInfo = sensor_msgs::CameraInfo;
  using ExactPolicy = message_filters::sync_policies::ExactTime<Image, CameraInfo, Image, CameraInfo>;
  using ApproxPolicy = message_filters::sync_policies::ApproximateTime<Image, CameraInfo, Image, CameraInfo>;

  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::SubscriberFilter left_image_, right_image_;
  message_filters::Subscriber<CameraInfo> left_info_, right_info_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_sync_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_sync_;
};

}  // namespace stereo_ga_pose
