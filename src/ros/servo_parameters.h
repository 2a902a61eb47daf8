// The servo's and the simulator's ROS parameters, read into the ROS-free structs. A pose parameter is either
// a map {translation: [x, y, z], quaternion: [x, y, z, w]} or a string "x y z qx qy qz qw" (what a launch
// file's string argument gives). Every error is a ConfigError naming the parameter.
#pragma once

#include <ros/ros.h>

#include <string>

#include "stereo_ga_pose/ServoConfig.h"
#include "stereo_ga_pose/control/pbvs_controller.h"

namespace stereo_ga_pose
{
/// The pose parameter `name` under `pnh`, or `fallback` when it is not set.
Pose readPoseParam(const ros::NodeHandle& pnh, const std::string& name, const Pose& fallback);
/// A number parameter (int or double) or `fallback`; a string or other type is an error naming it.
double readNumberParam(const ros::NodeHandle& pnh, const std::string& name, double fallback);

/// ~mode: false for eye_in_hand (also when unset), true for eye_to_hand; anything else is an error naming it.
bool readEyeToHandMode(const ros::NodeHandle& pnh);

/// ~mode (readEyeToHandMode), ~desired_pose (eye_in_hand) or ~desired_relative_pose (eye_to_hand, required),
/// ~gain/{lambda_0,lambda_inf,slope_0}, ~max_linear_mps, ~max_angular_rps, ~pose_timeout_s,
/// ~converged_translation_m, ~converged_rotation_rad; validated.
ServoParams readServoParams(const ros::NodeHandle& pnh);

ServoConfig toServoConfig(const ServoParams& p);
ServoParams fromServoConfig(const ServoConfig& c, ServoParams p);

}  // namespace stereo_ga_pose
