// The nodelet's outputs, built from the estimates alone: per model its pose, pose with covariance, tf and Estimate
// message; for all models together the markers and the debug overlay of both cameras (drawn from the estimates'
// evaluation points). One model publishes on the node's private namespace (~pose, ...); with several, each model's
// topics are under ~<frame_id>/ and the markers and debug image (~markers, ~debug_image) show every model.
// The pose goes out first; the overlay is drawn and published on its own thread, off the frame's path, at most
// ~debug_image_rate times a second, so watching it never delays a pose.
#pragma once

#include <geometry_msgs/Pose.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Header.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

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
  EstimatePublisher(ros::NodeHandle& pnh, const std::vector<ObjectModel>& models, double debug_rate_hz);
  ~EstimatePublisher();

  /// Whether this frame should carry evaluation points for the debug image: someone watches it, the drawing thread
  /// is idle and ~debug_image_rate allows another now.
  bool debugDue();
  /// Whether someone watches the debug image.
  bool debugWatched() const { return debug_pub_.getNumSubscribers() > 0; }
  /// Everything for one frame: `estimates` and `child_frames` one per model, in the constructor's order; pose,
  /// covariance, tf and markers only for valid estimates. With `debug` (a frame debugDue() chose), the overlay is
  /// handed to the drawing thread after everything else is out.
  void publish(const std::vector<PoseEstimate>& estimates, const std_msgs::Header& header,
               const std::vector<std::string>& child_frames, bool publish_tf, const DebugFrame* debug);
  /// Every model's Estimate message for a frame that produced no estimate, with the reason.
  void publishError(const std_msgs::Header& header, const std::string& backend, const std::string& error);
  /// The topic model `i`'s poses go out on.
  std::string poseTopic(std::size_t i) const { return outputs_[i].pose_pub.getTopic(); }

 private:
  struct ModelOutput
  {
    ObjectModel model;
    std::vector<double> sphere_hue;
    ros::Publisher pose_pub, pose_cov_pub, estimate_pub;
  };
  struct DebugJob
  {
    std::vector<PoseEstimate> estimates;
    std_msgs::Header header;
    DebugFrame frame;
  };
  void publishPose(const ModelOutput& out, const PoseEstimate& e, const geometry_msgs::Pose& pose,
                   const std_msgs::Header& header, const std::string& child_frame, bool publish_tf);
  void addMarkers(const ModelOutput& out, const PoseEstimate& e, const std_msgs::Header& header,
                  visualization_msgs::MarkerArray* arr) const;
  void drawLoop();
  void publishDebug(const DebugJob& job);

  std::vector<ModelOutput> outputs_;
  ros::Publisher markers_pub_;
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
