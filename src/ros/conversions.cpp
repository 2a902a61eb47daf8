#include "stereo_ga_pose/ros/conversions.h"

#include <sensor_msgs/image_encodings.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdint>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace ros_conversions
{
CameraCalibration fromCameraInfo(const sensor_msgs::CameraInfo& info)
{
  CameraCalibration c;
  c.width = static_cast<int>(info.width);
  c.height = static_cast<int>(info.height);
  std::copy(info.K.begin(), info.K.end(), c.K.begin());
  std::copy(info.R.begin(), info.R.end(), c.R.begin());
  std::copy(info.P.begin(), info.P.end(), c.P.begin());
  c.distortion_model = info.distortion_model;
  c.D = info.D;
  c.has_P = std::any_of(info.P.begin(), info.P.end(), [](double v) { return v != 0.0; });
  return c;
}

sensor_msgs::CameraInfo toCameraInfo(const CameraCalibration& c)
{
  sensor_msgs::CameraInfo m;
  m.width = c.width;
  m.height = c.height;
  m.distortion_model = c.distortion_model.empty() ? "plumb_bob" : c.distortion_model;
  m.D = c.D;
  std::copy(c.K.begin(), c.K.end(), m.K.begin());
  std::copy(c.R.begin(), c.R.end(), m.R.begin());
  std::copy(c.P.begin(), c.P.end(), m.P.begin());
  return m;
}

namespace
{
YAML::Node toNode(const XmlRpc::XmlRpcValue& v)
{
  XmlRpc::XmlRpcValue& m = const_cast<XmlRpc::XmlRpcValue&>(v);  // XmlRpc's accessors are not const
  switch (v.getType())
  {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return YAML::Node(static_cast<bool>(m));
    case XmlRpc::XmlRpcValue::TypeInt:
      return YAML::Node(static_cast<int>(m));
    case XmlRpc::XmlRpcValue::TypeDouble:
      return YAML::Node(static_cast<double>(m));
    case XmlRpc::XmlRpcValue::TypeString:
      return YAML::Node(static_cast<std::string>(m));
    case XmlRpc::XmlRpcValue::TypeArray:
    {
      YAML::Node n(YAML::NodeType::Sequence);
      for (int i = 0; i < m.size(); ++i)
      {
        n.push_back(toNode(m[i]));
      }
      return n;
    }
    case XmlRpc::XmlRpcValue::TypeStruct:
    {
      YAML::Node n(YAML::NodeType::Map);
      for (auto it = m.begin(); it != m.end(); ++it)
      {
        n[it->first] = toNode(it->second);
      }
      return n;
    }
    default:
      return YAML::Node();
  }
}
}  // namespace

std::string toYaml(const XmlRpc::XmlRpcValue& value)
{
  YAML::Emitter out;
  out << toNode(value);
  return out.c_str();
}

geometry_msgs::Pose toPoseMsg(const Pose& p)
{
  geometry_msgs::Pose m;
  m.position.x = p.t.x();
  m.position.y = p.t.y();
  m.position.z = p.t.z();
  const Eigen::Quaterniond q = p.q.normalized();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  m.orientation.w = q.w();
  return m;
}

void checkImageMessage(const sensor_msgs::Image& img, const sensor_msgs::CameraInfo& info, const std::string& what)
{
  const std::uint64_t channels =
      sensor_msgs::image_encodings::isColor(img.encoding) || sensor_msgs::image_encodings::hasAlpha(img.encoding)
          ? static_cast<std::uint64_t>(sensor_msgs::image_encodings::numChannels(img.encoding))
          : 0;
  const auto fail = [&](const std::string& m) { throw InputError(what + ": " + m); };
  if (channels == 0 || sensor_msgs::image_encodings::bitDepth(img.encoding) != 8)
  {
    fail("encoding '" + clipped(img.encoding) + "' is not 8-bit colour (bgr8, rgb8, bgra8 or rgba8)");
  }
  if (img.width != info.width || img.height != info.height)
  {
    fail("image is " + std::to_string(img.width) + "x" + std::to_string(img.height) + " but its calibration says " +
         std::to_string(info.width) + "x" + std::to_string(info.height) + " (camera_info)");
  }
  const std::uint64_t row = static_cast<std::uint64_t>(img.width) * channels;
  if (static_cast<std::uint64_t>(img.step) < row)
  {
    fail("step " + std::to_string(img.step) + " is below width*channels = " + std::to_string(row));
  }
  const std::uint64_t need = static_cast<std::uint64_t>(img.height) * img.step;
  if (need > img.data.size())
  {
    fail("height*step = " + std::to_string(need) + " bytes but the message holds " + std::to_string(img.data.size()));
  }
}

}  // namespace ros_conversions
}  // namespace stereo_ga_pose
