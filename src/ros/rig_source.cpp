#include "rig_source.h"

#include <Eigen/Geometry>
#include <utility>

#include "stereo_ga_pose/ros/conversions.h"

namespace stereo_ga_pose
{
using sensor_msgs::CameraInfo;
using sensor_msgs::Image;

RigSource::RigSource(ros::NodeHandle& nh, std::string input, std::string extrinsics,
                     std::function<std::string(Input)> topic_of)
    : input_(std::move(input)), extrinsics_(std::move(extrinsics)), topic_of_(std::move(topic_of))
{
  if (extrinsics_ == "tf")
  {
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
  }
}

StereoRig RigSource::build(const CameraCalibration cal[2], const Image& l, const Image& r)
{
  if (input_ != "raw")
  {
    return StereoRig(cal[0], cal[1]);
  }
  if (extrinsics_ != "tf")
  {
    return StereoRig::raw(cal[0], cal[1]);
  }
  // A verging or pan-tilt head: where the right camera is at this image's stamp, from tf.
  if (l.header.frame_id.empty() || r.header.frame_id.empty() || l.header.frame_id == r.header.frame_id)
  {
    throw InputError("extrinsics: tf needs the two images in different optical frames, got '" + l.header.frame_id +
                         "' (" + topic_of_(Input::LeftImage) + ") and '" + r.header.frame_id + "' (" +
                         topic_of_(Input::RightImage) + ")",
                     Input::RightImage);
  }
  geometry_msgs::TransformStamped t;
  try
  {
    // p_right = T * p_left: the transform that takes left-frame coordinates into the right frame.
    t = tf_buffer_->lookupTransform(r.header.frame_id, l.header.frame_id, l.header.stamp, ros::Duration(0.05));
  }
  catch (const tf2::TransformException& ex)
  {
    throw InputError("extrinsics: tf has no transform from '" + l.header.frame_id + "' to '" + r.header.frame_id +
                         "' at the image stamp " + std::to_string(l.header.stamp.toSec()) + ": " + ex.what(),
                     Input::Unknown);
  }
  const auto& q = t.transform.rotation;
  const auto& v = t.transform.translation;
  RigExtrinsics e;
  e.R = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  e.t = Eigen::Vector3d(v.x, v.y, v.z);
  return StereoRig::raw(cal[0], cal[1], &e);
}

bool RigSource::update(const Image& l, const CameraInfo& li, const Image& r, const CameraInfo& ri,
                       const StereoRig* current, StereoRig* next)
{
  const auto same_info = [](const CameraInfo& a, const CameraInfo& b)
  {
    return a.P == b.P && a.K == b.K && a.R == b.R && a.D == b.D && a.distortion_model == b.distortion_model &&
           a.width == b.width && a.height == b.height;
  };
  const bool same = current && same_info(li, last_left_info_) && same_info(ri, last_right_info_);
  if (same && !perFrame())
  {
    return false;
  }
  CameraCalibration cal[2] = {ros_conversions::fromCameraInfo(li), ros_conversions::fromCameraInfo(ri)};
  for (int cam = 0; cam < 2 && !same; ++cam)  // under tf only the extrinsics change from frame to frame
  {
    const Input culprit = cam == 0 ? Input::LeftCalibration : Input::RightCalibration;
    try
    {
      // Rectified input projects through P and accepts any D (it is the raw camera's); raw input needs K and D.
      if (input_ == "raw")
      {
        cal[cam].validateRaw(topic_of_(culprit));
      }
      else
      {
        cal[cam].validate(topic_of_(culprit));
      }
    }
    catch (const ConfigError& e)
    {
      throw InputError(e.what(), culprit);
    }
  }
  StereoRig rig;
  try
  {
    rig = build(cal, l, r);
  }
  catch (const ConfigError& e)
  {
    throw InputError(topic_of_(Input::RightCalibration) + ": " + e.what(), Input::RightCalibration);
  }
  last_left_info_ = li;
  last_right_info_ = ri;
  if (same && current->extrinsics().R == rig.extrinsics().R && current->extrinsics().t == rig.extrinsics().t)
  {
    return false;  // tf extrinsics, and the right camera has not moved
  }
  *next = std::move(rig);
  return true;
}

}  // namespace stereo_ga_pose
