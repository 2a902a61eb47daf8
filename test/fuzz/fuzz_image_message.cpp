// Fuzz target: a sensor_msgs/Image + CameraInfo pair as a subscriber receives it, through the node's checks
// (ros_conversions::checkImageMessage, fromCameraInfo + validate); whatever passes is then read as the node
// reads it, as a cv::Mat over the message buffer, classified. Only InputError/ConfigError may come out, and
// no read may leave the buffer (ASan).
#include <sensor_msgs/image_encodings.h>

#include <cstdint>
#include <cstring>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/ros/conversions.h"

using namespace stereo_ga_pose;

namespace
{
template <typename T>
T take(const std::uint8_t*& p, const std::uint8_t* end)
{
  T v{};
  if (static_cast<std::size_t>(end - p) >= sizeof(T))
  {
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
  }
  return v;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  static const char* kEncodings[] = {"bgr8", "rgb8", "bgra8", "rgba8", "mono8", "16UC3", "yuv422", ""};
  const std::uint8_t* p = data;
  const std::uint8_t* end = data + size;
  sensor_msgs::Image img;
  sensor_msgs::CameraInfo info;
  img.height = take<std::uint32_t>(p, end) % 70000;
  img.width = take<std::uint32_t>(p, end) % 140000;
  img.step = take<std::uint32_t>(p, end);
  img.encoding = kEncodings[take<std::uint8_t>(p, end) % 8];
  info.width = take<std::uint8_t>(p, end) & 1 ? img.width : take<std::uint32_t>(p, end);
  info.height = take<std::uint8_t>(p, end) & 1 ? img.height : take<std::uint32_t>(p, end);
  for (double& v : info.P)
  {
    v = static_cast<double>(take<std::int16_t>(p, end));
  }
  img.data.assign(p, end);  // at most the fuzzer's input: far less than height*step claims, often
  static const LabelClassifier classifier({{"red", 340.0f, 20.0f, 0.35f, 0.15f}});
  try
  {
    ros_conversions::checkImageMessage(img, info, "/fuzz/left/image_rect_color");
    ros_conversions::fromCameraInfo(info).validate("/fuzz/left/camera_info");
    const int type = sensor_msgs::image_encodings::numChannels(img.encoding) == 4 ? CV_8UC4 : CV_8UC3;
    const cv::Mat view(static_cast<int>(img.height), static_cast<int>(img.width), type, img.data.data(), img.step);
    classifier.classify(view, pixelOrderFromEncoding(img.encoding), "fuzz image");
  }
  catch (const InputError&)
  {
  }
  catch (const ConfigError&)
  {
  }
  return 0;
}
