// A JPEG/PNG subscriber (sensor_msgs/CompressedImage on <topic>/compressed -> Image) for Debian, whose ROS 1
// packages lack compressed_image_transport. Registered as the transport `sgp_compressed`, a name that cannot
// clash with image_transport_plugins' `compressed`; the node picks it for `image_transport: compressed` only
// when that plugin is not installed.
#include <cv_bridge/cv_bridge.h>
#include <image_transport/simple_subscriber_plugin.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/image_encodings.h>

#include <opencv2/imgcodecs.hpp>
#include <pluginlib/class_list_macros.hpp>

namespace stereo_ga_pose
{
class CompressedSubscriber : public image_transport::SimpleSubscriberPlugin<sensor_msgs::CompressedImage>
{
 public:
  std::string getTransportName() const override { return "sgp_compressed"; }

 protected:
  // The standard topic, so bags and publishers of the `compressed` transport work unchanged.
  std::string getTopicToSubscribe(const std::string& base_topic) const override { return base_topic + "/compressed"; }

  void internalCallback(const sensor_msgs::CompressedImageConstPtr& msg, const Callback& user_cb) override
  {
    cv::Mat img;
    try
    {
      img = cv::imdecode(cv::Mat(msg->data), cv::IMREAD_COLOR);
    }
    catch (const cv::Exception& e)
    {
      ROS_ERROR_THROTTLE(1.0, "compressed image on %s cannot be decoded: %s", getTopic().c_str(), e.what());
      return;
    }
    if (img.empty())
    {
      ROS_ERROR_THROTTLE(1.0, "compressed image on %s (format '%s') cannot be decoded", getTopic().c_str(),
                         msg->format.c_str());
      return;
    }
    user_cb(cv_bridge::CvImage(msg->header, sensor_msgs::image_encodings::BGR8, img).toImageMsg());
  }
};

}  // namespace stereo_ga_pose

PLUGINLIB_EXPORT_CLASS(stereo_ga_pose::CompressedSubscriber, image_transport::SubscriberPlugin)
