// ROS-only helpers for rostests that link catkin and nothing of the package (no renderer, no OpenCV):
// ros_test_util.h has the ones that need the package's libraries.
#pragma once

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_srvs/SetBool.h>

#include <string>

namespace stereo_ga_pose
{
namespace rostest_util
{
/// Calls the std_srvs/SetBool service `service` with `on`, waiting up to 30 s for it: its reply's success, and its
/// message in `message` when given. A service that does not answer is a test failure (and false).
inline bool callSetBool(const std::string& service, bool on, std::string* message = nullptr)
{
  std_srvs::SetBool s;
  s.request.data = on;
  if (!ros::service::waitForService(service, ros::Duration(30.0)) || !ros::service::call(service, s))
  {
    ADD_FAILURE() << service << " did not answer";
    return false;
  }
  if (message)
  {
    *message = s.response.message;
  }
  return s.response.success;
}

}  // namespace rostest_util
}  // namespace stereo_ga_pose
