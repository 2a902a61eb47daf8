// node_bench: publishes rendered 640x480 stereo pairs (raw, stamped now) to a running stereo_ga_pose at a
// given rate for a given time and reports what came back: poses per second, drops, and the latency from
// publication to pose receipt (median, p99). Run against the node with tracking on, as on a robot.
#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <mutex>

#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/stereo_renderer.h"
#include "stereo_ga_pose/ros/conversions.h"

using namespace stereo_ga_pose;

int main(int argc, char** argv)
{
  ros::init(argc, argv, "node_bench");
  ros::NodeHandle nh, pnh("~");
  const double rate = pnh.param("rate", 100.0), seconds = pnh.param("duration", 10.0);
  const std::string ns = pnh.param<std::string>("camera", "/bench");
  const ObjectModel model = ObjectModel::loadFile(ros::package::getPath("stereo_ga_pose") + "/config/model_4ball.yaml");
  const StereoRenderer renderer(model, RenderOptions());
  const std::vector<Pose> poses = renderer.movingSequence(30, 30.0, 2);
  std::vector<sensor_msgs::ImagePtr> left, right;
  for (const Pose& p : poses)
  {
    cv::Mat l, r;
    renderer.render(p, SceneExtras(), 1, &l, &r);
    left.push_back(cv_bridge::CvImage(std_msgs::Header(), "bgr8", l).toImageMsg());
    right.push_back(cv_bridge::CvImage(std_msgs::Header(), "bgr8", r).toImageMsg());
  }
  sensor_msgs::CameraInfo li = ros_conversions::toCameraInfo(renderer.left()),
                          ri = ros_conversions::toCameraInfo(renderer.right());
  ros::Publisher pl = nh.advertise<sensor_msgs::Image>(ns + "/left/image_rect_color", 10);
  ros::Publisher pr = nh.advertise<sensor_msgs::Image>(ns + "/right/image_rect_color", 10);
  ros::Publisher cl = nh.advertise<sensor_msgs::CameraInfo>(ns + "/left/camera_info", 10);
  ros::Publisher cr = nh.advertise<sensor_msgs::CameraInfo>(ns + "/right/camera_info", 10);
  std::mutex mutex;  // the pose callback runs on the spinner thread, so its arrival time is exact
  std::vector<double> latency_ms;
  std::size_t received = 0;
  std::atomic<bool> measuring{false};
  ros::Subscriber sub = nh.subscribe<geometry_msgs::PoseStamped>(
      pnh.param<std::string>("pose_topic", "/stereo_ga_pose/pose"), 100,
      [&](const geometry_msgs::PoseStampedConstPtr& m)
      {
        const ros::Time now = ros::Time::now();
        std::lock_guard<std::mutex> lock(mutex);
        if (measuring)
        {
          ++received;
          latency_ms.push_back((now - m->header.stamp).toSec() * 1000.0);
        }
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const ros::WallTime wait_end = ros::WallTime::now() + ros::WallDuration(10.0);
  while (ros::ok() && (pl.getNumSubscribers() == 0 || pr.getNumSubscribers() == 0 || sub.getNumPublishers() == 0) &&
         ros::WallTime::now() < wait_end)
  {
    ros::WallDuration(0.05).sleep();
  }
  std::size_t sent = 0, warm = static_cast<std::size_t>(rate);  // one second of warm-up (cold search, lock)
  ros::WallRate r(rate);
  const std::size_t total = warm + static_cast<std::size_t>(rate * seconds);
  for (std::size_t i = 0; ros::ok() && i < total; ++i)
  {
    measuring = i >= warm;
    // Each pose held for 3 frames (about 30 Hz of motion at 100 Hz), the sequence played forth and back so
    // the marker never jumps: what is measured is tracking, as on a robot.
    const std::size_t n = left.size(), period = 2 * n - 2, step = (i / 3) % period;
    const std::size_t k = step < n ? step : period - step;
    std_msgs::Header h;
    h.stamp = ros::Time::now();
    h.frame_id = "bench_left_optical";
    h.seq = static_cast<std::uint32_t>(i);
    left[k]->header = right[k]->header = li.header = ri.header = h;
    pl.publish(left[k]);
    pr.publish(right[k]);
    cl.publish(li);
    cr.publish(ri);
    sent += measuring;
    r.sleep();
  }
  const ros::WallTime drain = ros::WallTime::now() + ros::WallDuration(0.5);
  while (ros::WallTime::now() < drain)
  {
    ros::WallDuration(0.005).sleep();
  }
  measuring = false;
  std::lock_guard<std::mutex> lock(mutex);
  const auto pct = [&](double q) { return percentile(latency_ms, q); };
  std::printf(
      "input_rate_hz: %.1f\nsent: %zu\nposes: %zu\nreceived_fraction: %.3f\nlatency_ms_median: %.2f\nlatency_ms_p99: "
      "%.2f\n",
      rate, sent, received, sent ? static_cast<double>(received) / sent : 0.0, pct(0.5), pct(0.99));
  return 0;
}
