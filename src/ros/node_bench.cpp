// node_bench: publishes rendered 640x480 stereo pairs (raw, stamped now) to a running stereo_ga_pose at a
// given rate and reports what came back: poses per second, drops, and the latency from publication to pose
// receipt (median, p99). Run against the node with tracking on, as on a robot.
// Soak mode (`_soak_frames:=N`): N frames at the rate with `_malformed_fraction` of them malformed (mono8,
// size mismatch, a height*step that wraps 32 bits, NaN fx, truncated data, in turn); prints the delivered and
// processed fractions, the errors the node reported, and the node's RSS and thread count at start, middle and
// end (read from /proc through the node's getPid). `_debug_subscriber:=true` also subscribes to ~debug_image.
#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/master.h>
#include <ros/network.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <limits>
#include <mutex>

#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/stereo_renderer.h"
#include "stereo_ga_pose/ros/conversions.h"

using namespace stereo_ga_pose;

namespace
{
// The process id of a ROS node, through the master's lookupNode and the node's own getPid; -1 if unknown.
int nodePid(const std::string& node)
{
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = node;
  if (!ros::master::execute("lookupNode", args, result, payload, false))
  {
    return -1;
  }
  std::string host, path;
  std::uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(payload), host, port))
  {
    return -1;
  }
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue pargs, pres;
  pargs[0] = ros::this_node::getName();
  if (!client.execute("getPid", pargs, pres) || pres.getType() != XmlRpc::XmlRpcValue::TypeArray || pres.size() < 3)
  {
    return -1;
  }
  return static_cast<int>(pres[2]);
}

// VmRSS (kB) and Threads of a process from /proc/<pid>/status.
std::pair<long, long> rssAndThreads(int pid)
{
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  long rss = -1, threads = -1;
  for (std::string line; std::getline(in, line);)
  {
    if (line.rfind("VmRSS:", 0) == 0)
    {
      rss = std::stol(line.substr(6));
    }
    else if (line.rfind("Threads:", 0) == 0)
    {
      threads = std::stol(line.substr(8));
    }
  }
  return {rss, threads};
}

// The k-th kind of malformed frame, applied to copies of the messages.
void malform(int kind, sensor_msgs::Image& l, sensor_msgs::CameraInfo& li)
{
  switch (kind % 5)
  {
    case 0:
      l.encoding = "mono8";
      l.step = l.width;
      l.data.resize(static_cast<std::size_t>(l.step) * l.height);
      break;
    case 1:
      li.width = 320;
      li.height = 240;
      break;
    case 2:
      l.height = li.height = 16384;
      l.width = li.width = 87402;
      l.step = 262208;
      l.data.assign(1u << 20, 0);
      break;
    case 3:
      li.P[0] = std::numeric_limits<double>::quiet_NaN();
      break;
    default:
      l.data.resize(l.data.size() / 2);
      break;
  }
}
}  // namespace

int main(int argc, char** argv)
{
  ros::init(argc, argv, "node_bench");
  ros::NodeHandle nh, pnh("~");
  const double rate = pnh.param("rate", 100.0), seconds = pnh.param("duration", 10.0);
  const int soak_frames = pnh.param("soak_frames", 0);
  const double malformed_fraction = pnh.param("malformed_fraction", 0.01);
  const std::string ns = pnh.param<std::string>("camera", "/bench");
  const std::string node = pnh.param<std::string>("node", "/stereo_ga_pose");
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
  const sensor_msgs::CameraInfo li0 = ros_conversions::toCameraInfo(renderer.left()),
                                ri0 = ros_conversions::toCameraInfo(renderer.right());
  ros::Publisher pl = nh.advertise<sensor_msgs::Image>(ns + "/left/image_rect_color", 10);
  ros::Publisher pr = nh.advertise<sensor_msgs::Image>(ns + "/right/image_rect_color", 10);
  ros::Publisher cl = nh.advertise<sensor_msgs::CameraInfo>(ns + "/left/camera_info", 10);
  ros::Publisher cr = nh.advertise<sensor_msgs::CameraInfo>(ns + "/right/camera_info", 10);
  std::mutex mutex;  // the callbacks run on the spinner thread, so arrival times are exact
  std::vector<double> latency_ms;
  std::size_t received = 0, estimates = 0, errors = 0;
  std::atomic<bool> measuring{false};
  ros::Subscriber sub = nh.subscribe<geometry_msgs::PoseStamped>(
      pnh.param<std::string>("pose_topic", node + "/pose"), 100,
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
  ros::Subscriber est_sub = nh.subscribe<stereo_ga_pose::Estimate>(node + "/estimate", 100,
                                                                   [&](const stereo_ga_pose::EstimateConstPtr& e)
                                                                   {
                                                                     std::lock_guard<std::mutex> lock(mutex);
                                                                     if (measuring)
                                                                     {
                                                                       ++estimates;
                                                                       errors += !e->error.empty();
                                                                     }
                                                                   });
  // `_debug_subscriber:=true`: also watch ~debug_image, as rqt_image_view or rviz would.
  std::size_t debug_images = 0;
  ros::Subscriber debug_sub;
  if (pnh.param("debug_subscriber", false))
  {
    debug_sub = nh.subscribe<sensor_msgs::Image>(node + "/debug_image", 2,
                                                 [&](const sensor_msgs::ImageConstPtr&)
                                                 {
                                                   std::lock_guard<std::mutex> lock(mutex);
                                                   debug_images += measuring;
                                                 });
  }
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const ros::WallTime wait_end = ros::WallTime::now() + ros::WallDuration(10.0);
  while (ros::ok() && (pl.getNumSubscribers() == 0 || pr.getNumSubscribers() == 0 || sub.getNumPublishers() == 0) &&
         ros::WallTime::now() < wait_end)
  {
    ros::WallDuration(0.05).sleep();
  }
  const int pid = soak_frames > 0 ? nodePid(node) : -1;
  std::vector<std::pair<long, long>> usage;  // (RSS kB, threads) at start, middle, end
  std::size_t sent = 0, malformed = 0, warm = static_cast<std::size_t>(rate);  // one second of warm-up
  ros::WallRate r(rate);
  const std::size_t measured =
      soak_frames > 0 ? static_cast<std::size_t>(soak_frames) : static_cast<std::size_t>(rate * seconds);
  const std::size_t total = warm + measured;
  const std::size_t every = malformed_fraction > 0 ? static_cast<std::size_t>(1.0 / malformed_fraction) : 0;
  for (std::size_t i = 0; ros::ok() && i < total; ++i)
  {
    measuring = i >= warm;
    if (pid > 0 && (i == warm || i == warm + measured / 2))
    {
      usage.push_back(rssAndThreads(pid));
    }
    // Each pose held for 3 frames (about 30 Hz of motion at 100 Hz), the sequence played forth and back so
    // the marker never jumps: what is measured is tracking, as on a robot.
    const std::size_t n = left.size(), period = 2 * n - 2, step = (i / 3) % period;
    const std::size_t k = step < n ? step : period - step;
    std_msgs::Header h;
    h.stamp = ros::Time::now();
    h.frame_id = "bench_left_optical";
    h.seq = static_cast<std::uint32_t>(i);
    sensor_msgs::CameraInfo li = li0, ri = ri0;
    li.header = ri.header = h;
    left[k]->header = right[k]->header = h;
    if (soak_frames > 0 && measuring && every > 0 && (i - warm) % every == every / 2)
    {
      sensor_msgs::Image bad = *left[k];
      malform(static_cast<int>(malformed++), bad, li);
      pl.publish(bad);
    }
    else
    {
      pl.publish(left[k]);
    }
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
  if (pid > 0)
  {
    usage.push_back(rssAndThreads(pid));
  }
  measuring = false;
  std::lock_guard<std::mutex> lock(mutex);
  const auto pct = [&](double q) { return percentile(latency_ms, q); };
  std::printf(
      "input_rate_hz: %.1f\nsent: %zu\nposes: %zu\nreceived_fraction: %.3f\nlatency_ms_median: %.2f\nlatency_ms_p99: "
      "%.2f\n",
      rate, sent, received, sent ? static_cast<double>(received) / sent : 0.0, pct(0.5), pct(0.99));
  if (debug_sub)
  {
    std::printf("debug_images: %zu\n", debug_images);
  }
  if (soak_frames > 0)
  {
    std::printf("malformed_sent: %zu\nestimates: %zu\nprocessed_fraction: %.3f\nerrors_reported: %zu\n", malformed,
                estimates, sent ? static_cast<double>(estimates) / sent : 0.0, errors);
    const char* when[3] = {"start", "middle", "end"};
    for (std::size_t i = 0; i < usage.size() && i < 3; ++i)
    {
      std::printf("node_rss_kb_%s: %ld\nnode_threads_%s: %ld\n", when[i], usage[i].first, when[i], usage[i].second);
    }
    if (pid <= 0)
    {
      std::printf("node_rss_kb_start: nan (the pid of %s is unknown)\n", node.c_str());
    }
  }
  return 0;
}
