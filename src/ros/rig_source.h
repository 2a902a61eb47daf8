// Where the node's stereo rig comes from: the two camera_info messages (validated on every change) and, for raw
// input with `extrinsics: tf`, the right camera's pose from tf at each image stamp.
#pragma once

#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <functional>
#include <memory>
#include <string>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
class RigSource
{
 public:
  /// `input`: "rectified" or "raw"; `extrinsics`: "camera_info" or "tf" (raw input only; starts a tf listener).
  /// `topic_of` names the topic behind each input, for error messages.
  RigSource(ros::NodeHandle& nh, std::string input, std::string extrinsics, std::function<std::string(Input)> topic_of);

  /// The rig for this frame, into `next`, when it differs from `current` (the estimator's rig; null when there is
  /// none yet): a changed camera_info, or (tf extrinsics) a moved right camera. False when `current` still holds.
  /// Throws InputError naming the culprit topic; nothing is kept from a refused frame, so the next one is checked
  /// again.
  bool update(const sensor_msgs::Image& l, const sensor_msgs::CameraInfo& li, const sensor_msgs::Image& r,
              const sensor_msgs::CameraInfo& ri, const StereoRig* current, StereoRig* next);
  /// Extrinsics from tf: each frame's rig differs only in the right camera's pose, so a track may be kept.
  bool perFrame() const { return input_ == "raw" && extrinsics_ == "tf"; }

 private:
  StereoRig build(const CameraCalibration cal[2], const sensor_msgs::Image& l, const sensor_msgs::Image& r);

  std::string input_, extrinsics_;
  std::function<std::string(Input)> topic_of_;
  sensor_msgs::CameraInfo last_left_info_, last_right_info_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
};

}  // namespace stereo_ga_pose
