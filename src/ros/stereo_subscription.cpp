#include "stereo_subscription.h"

#include <image_transport/subscriber_plugin.h>

#include <algorithm>
#include <boost/bind/bind.hpp>
#include <mutex>
#include <pluginlib/class_loader.hpp>
#include <vector>

namespace stereo_ga_pose
{
namespace
{
// image_transport keeps one plugin loader per ImageTransport. Two nodelets of one manager that open the same
// transport at the same moment (image_proc's two debayer nodelets, once this nodelet subscribes to both
// cameras behind them) race in class_loader: the second can find the library loaded but none of its
// factories, throws "no factory exists", and takes the manager down. Loading this package's transport once,
// from onInit while the manager still loads nodelets one at a time and before anything subscribes, leaves its
// factories registered for every later loader. Never unloaded.
void preloadCompressedTransport()
{
  static std::once_flag once;
  std::call_once(once,
                 []
                 {
                   try
                   {
                     auto* loader = new pluginlib::ClassLoader<image_transport::SubscriberPlugin>(
                         "image_transport", "image_transport::SubscriberPlugin");
                     loader->loadLibraryForClass("image_transport/sgp_compressed_sub");
                   }
                   catch (const std::exception& e)
                   {
                     ROS_WARN("stereo_ga_pose: could not preload the sgp_compressed transport: %s", e.what());
                   }
                 });
}
}  // namespace

StereoSubscription::StereoSubscription(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name,
                                       const Options& o, Callback synced, std::function<void(int cam)> arrived)
{
  preloadCompressedTransport();
  const int queue = std::max(1, o.queue_size);
  // TCP_NODELAY: without it the small camera_info messages wait for Nagle's timer, a frame of latency.
  const ros::TransportHints ros_hints = o.tcp_nodelay ? ros::TransportHints().tcpNoDelay() : ros::TransportHints();
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  std::string transport = o.image_transport;
  if (transport == "compressed")
  {
    // image_transport_plugins' decoder when installed; else this package's own (same topic, same messages).
    const std::vector<std::string> loadable = it_->getLoadableTransports();
    const bool standard =
        std::any_of(loadable.begin(), loadable.end(),
                    [](const std::string& t) { return t == "compressed" || t == "image_transport/compressed"; });
    if (!standard)
    {
      transport = "sgp_compressed";
      ROS_INFO(
          "%s: image_transport 'compressed' is not installed (image_transport_plugins); using this "
          "package's sgp_compressed decoder on the same topics",
          name.c_str());
    }
  }
  // The transport is decided above: hints must not read ~image_transport again (that would undo the choice),
  // so they look in a namespace no one writes.
  const image_transport::TransportHints hints(transport, ros_hints, ros::NodeHandle(pnh, "resolved_transport"),
                                              "image_transport");
  // Resolved here: this image_transport does not apply remappings to the transport's sub-topic.
  left_image_.subscribe(*it_, nh.resolveName("left/" + o.image), queue, hints);
  right_image_.subscribe(*it_, nh.resolveName("right/" + o.image), queue, hints);
  left_info_.subscribe(nh, "left/camera_info", queue, ros_hints);
  right_info_.subscribe(nh, "right/camera_info", queue, ros_hints);
  for (int cam = 0; cam < 2; ++cam)
  {
    (cam == 0 ? left_image_ : right_image_)
        .registerCallback(boost::function<void(const sensor_msgs::ImageConstPtr&)>(
            [arrived, cam](const sensor_msgs::ImageConstPtr&) { arrived(cam); }));
  }
  // The synchronizer calls with nine arguments (the unused ones NullType): bind keeps the four.
  using boost::placeholders::_1;
  using boost::placeholders::_2;
  using boost::placeholders::_3;
  using boost::placeholders::_4;
  const auto cb = boost::bind<void>(synced, _1, _2, _3, _4);
  if (o.approximate_sync)
  {
    approx_sync_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(ApproxPolicy(queue), left_image_,
                                                                                 left_info_, right_image_, right_info_);
    approx_sync_->registerCallback(cb);
  }
  else
  {
    exact_sync_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(queue), left_image_,
                                                                               left_info_, right_image_, right_info_);
    exact_sync_->registerCallback(cb);
  }
}

StereoSubscription::~StereoSubscription()
{
  exact_sync_.reset();
  approx_sync_.reset();
}

std::string StereoSubscription::topic(Input input) const
{
  switch (input)
  {
    case Input::LeftImage:
      return left_image_.getTopic();
    case Input::RightImage:
      return right_image_.getTopic();
    case Input::LeftCalibration:
      return left_info_.getTopic();
    case Input::RightCalibration:
      return right_info_.getTopic();
    case Input::Extrinsics:
      return "tf";
    case Input::Unknown:
      break;
  }
  return left_image_.getTopic() + " / " + right_image_.getTopic();
}

}  // namespace stereo_ga_pose
