// Conversions between ROS messages/parameters and the ROS-free core: CameraInfo to CameraCalibration, and
// a parameter tree (XmlRpc) to the YAML text the core parses, so the node and the CLI share one parser.
#pragma once

#include <XmlRpcValue.h>
#include <geometry_msgs/Pose.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <string>

#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
namespace ros_conversions
{
/// Copies size, K, D, R and P; P counts as missing when all its entries are zero (an unset CameraInfo).
CameraCalibration fromCameraInfo(const sensor_msgs::CameraInfo& info);
/// The CameraInfo of a calibration (header left empty), as a driver would publish it.
sensor_msgs::CameraInfo toCameraInfo(const CameraCalibration& c);

/// The YAML text of a parameter tree (maps, lists, scalars), for EstimatorParams::fromYamlString.
std::string toYaml(const XmlRpc::XmlRpcValue& value);

geometry_msgs::Pose toPoseMsg(const Pose& p);

/// Checks an image message before any conversion, in 64-bit arithmetic (cv_bridge checks height*step in 32
/// bits, which a crafted message wraps): 8-bit 3 or 4 channels, step >= width*channels, height*step <=
/// data.size(), and the size its calibration gives. Throws InputError naming `what` (the topic).
void checkImageMessage(const sensor_msgs::Image& img, const sensor_msgs::CameraInfo& info, const std::string& what);

}  // namespace ros_conversions
}  // namespace stereo_ga_pose
