#include "rig_source.h"

#include <Eigen/Geometry>
#include <sstream>
#include <utility>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/ros/conversions.h"

namespace stereo_ga_pose
{
namespace
{
// "left camera: P must ..." -> "P must ...": the caller names the topic instead.
std::string withoutCameraPrefix(const std::string& what)
{
  for (const char* p : {"left camera: ", "right camera: "})
  {
    if (what.rfind(p, 0) == 0)
    {
      return what.substr(std::string(p).size());
    }
  }
  return what;
}
}  // namespace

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
    throw InputError("extrinsics: tf needs the two images in different optical frames, got '" +
                         clipped(l.header.frame_id) + "' (" + topic_of_(Input::LeftImage) + ") and '" +
                         clipped(r.header.frame_id) + "' (" + topic_of_(Input::RightImage) + ")",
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
    throw InputError("extrinsics: tf has no transform from '" + clipped(l.header.frame_id) + "' to '" +
                         clipped(r.header.frame_id) + "' at the image stamp " + std::to_string(l.header.stamp.toSec()) +
                         ": " + clipped(ex.what(), 300),
                     Input::Extrinsics);
  }
  const auto& q = t.transform.rotation;
  const auto& v = t.transform.translation;
  const std::string which =
      "extrinsics: tf from '" + clipped(l.header.frame_id) + "' to '" + clipped(r.header.frame_id) + "'";
  const Eigen::Vector4d qv(q.x, q.y, q.z, q.w);
  const Eigen::Vector3d tv(v.x, v.y, v.z);
  if (!qv.allFinite() || !(qv.norm() > 1e-6))
  {
    throw InputError(which + ": the rotation is not a finite, non-zero quaternion", Input::Extrinsics);
  }
  if (!tv.allFinite() || tv.norm() > 1000.0)
  {
    std::ostringstream os;
    os << which << ": translation (" << tv.x() << ", " << tv.y() << ", " << tv.z()
       << ") m must be finite and at most 1000 m";
    throw InputError(os.str(), Input::Extrinsics);
  }
  RigExtrinsics e;
  e.R = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  e.t = tv;
  try
  {
    return StereoRig::raw(cal[0], cal[1], &e);
  }
  catch (const ConfigError& ex)
  {
    // The cameras passed on their own (update() checked them): what is left is the tf's.
    throw InputError(which + ": " + withoutCameraPrefix(ex.what()), Input::Extrinsics);
  }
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
    // The cross-camera checks say which camera's matrix is wrong ("left camera: ..." or "right camera: ...").
    const std::string what = e.what();
    const Input culprit = what.rfind("left camera", 0) == 0 ? Input::LeftCalibration : Input::RightCalibration;
    throw InputError(topic_of_(culprit) + ": " + withoutCameraPrefix(what), culprit);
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
