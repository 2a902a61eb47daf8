#include "bench_driver.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/master.h>
#include <ros/network.h>
#include <ros/package.h>
#include <unistd.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include <boost/make_shared.hpp>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/core/statistics.h"
#include "stereo_ga_pose/render/stereo_renderer.h"
#include "stereo_ga_pose/ros/conversions.h"

namespace stereo_ga_pose
{
namespace
{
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

BenchDriver::Options BenchDriver::Options::fromParams(const ros::NodeHandle& pnh)
{
  Options o;
  o.rate = pnh.param("rate", o.rate);
  o.duration = pnh.param("duration", o.duration);
  o.soak_frames = pnh.param("soak_frames", o.soak_frames);
  o.malformed_fraction = pnh.param("malformed_fraction", o.malformed_fraction);
  o.camera = pnh.param("camera", o.camera);
  o.node = pnh.param("node", o.node);
  o.pose_topic = pnh.param("pose_topic", o.pose_topic);
  o.debug_subscriber = pnh.param("debug_subscriber", o.debug_subscriber);
  o.wait_for_node = pnh.param("wait_for_node", o.wait_for_node);
  const auto bad = [&](const char* name, const std::string& why)
  { throw std::invalid_argument(pnh.resolveName(name) + ": " + why); };
  if (!(o.rate > 0.0 && o.rate <= 100000.0))
  {
    bad("rate", "must be in (0, 100000] frames per second, got " + std::to_string(o.rate));
  }
  if (!(o.duration > 0.0) && o.soak_frames <= 0)
  {
    bad("duration", "must be > 0 seconds, got " + std::to_string(o.duration));
  }
  if (!(o.malformed_fraction >= 0.0 && o.malformed_fraction <= 1.0))
  {
    bad("malformed_fraction", "must be in [0, 1], got " + std::to_string(o.malformed_fraction));
  }
  if (o.pose_topic.empty())
  {
    o.pose_topic = o.node + "/pose";
  }
  return o;
}

BenchDriver::BenchDriver(ros::NodeHandle nh, const Options& options, bool in_process)
    : nh_(nh), o_(options), in_process_(in_process)
{
  const ObjectModel model = ObjectModel::loadFile(ros::package::getPath("stereo_ga_pose") + "/config/model_4ball.yaml");
  const StereoRenderer renderer(model, RenderOptions());
  for (const Pose& p : renderer.movingSequence(30, 30.0, 2))
  {
    cv::Mat l, r;
    renderer.render(p, SceneExtras(), 1, &l, &r);
    left_.push_back({cv_bridge::CvImage(std_msgs::Header(), "bgr8", l).toImageMsg()});
    right_.push_back({cv_bridge::CvImage(std_msgs::Header(), "bgr8", r).toImageMsg()});
  }
  left_info_ = ros_conversions::toCameraInfo(renderer.left());
  right_info_ = ros_conversions::toCameraInfo(renderer.right());
  pl_ = nh_.advertise<sensor_msgs::Image>(o_.camera + "/left/image_rect_color", 10);
  pr_ = nh_.advertise<sensor_msgs::Image>(o_.camera + "/right/image_rect_color", 10);
  cl_ = nh_.advertise<sensor_msgs::CameraInfo>(o_.camera + "/left/camera_info", 10);
  cr_ = nh_.advertise<sensor_msgs::CameraInfo>(o_.camera + "/right/camera_info", 10);
  pose_sub_ = nh_.subscribe<geometry_msgs::PoseStamped>(
      o_.pose_topic, 100,
      [this](const geometry_msgs::PoseStampedConstPtr& m)
      {
        const ros::Time now = ros::Time::now();
        std::lock_guard<std::mutex> lock(mutex_);
        if (measuring_)
        {
          ++received_;
          latency_ms_.push_back((now - m->header.stamp).toSec() * 1000.0);
        }
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  estimate_sub_ = nh_.subscribe<stereo_ga_pose::Estimate>(o_.node + "/estimate", 100,
                                                          [this](const stereo_ga_pose::EstimateConstPtr& e)
                                                          {
                                                            std::lock_guard<std::mutex> lock(mutex_);
                                                            if (measuring_)
                                                            {
                                                              ++estimates_;
                                                              errors_ += !e->error.empty();
                                                            }
                                                          });
  if (o_.debug_subscriber)  // as rqt_image_view or rviz would
  {
    debug_sub_ = nh_.subscribe<sensor_msgs::Image>(o_.node + "/debug_image", 2,
                                                   [this](const sensor_msgs::ImageConstPtr&)
                                                   {
                                                     std::lock_guard<std::mutex> lock(mutex_);
                                                     debug_images_ += measuring_;
                                                   });
  }
}

sensor_msgs::ImagePtr BenchDriver::freeCopy(std::vector<sensor_msgs::ImagePtr>& pool)
{
  for (const sensor_msgs::ImagePtr& m : pool)
  {
    if (m.use_count() == 1)  // only the pool holds it: no subscriber can still read it
    {
      return m;
    }
  }
  pool.push_back(boost::make_shared<sensor_msgs::Image>(*pool.front()));
  ++copies_;
  return pool.back();
}

// The process id of the node: this one in process, else through the master's lookupNode and the node's own
// getPid; -1 if unknown.
int BenchDriver::nodePid() const
{
  if (in_process_)
  {
    return static_cast<int>(::getpid());
  }
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = o_.node;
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

void BenchDriver::run()
{
  const ros::WallTime wait_end = ros::WallTime::now() + ros::WallDuration(o_.wait_for_node);
  while (ros::ok() &&
         (pl_.getNumSubscribers() == 0 || pr_.getNumSubscribers() == 0 || pose_sub_.getNumPublishers() == 0) &&
         ros::WallTime::now() < wait_end)
  {
    ros::WallDuration(0.05).sleep();
  }
  connected_ = pl_.getNumSubscribers() > 0 && pr_.getNumSubscribers() > 0 && pose_sub_.getNumPublishers() > 0;
  pid_ = o_.soak_frames > 0 ? nodePid() : -1;
  const std::size_t warm = static_cast<std::size_t>(o_.rate);  // one second of warm-up
  const std::size_t measured =
      o_.soak_frames > 0 ? static_cast<std::size_t>(o_.soak_frames) : static_cast<std::size_t>(o_.rate * o_.duration);
  const std::size_t total = warm + measured;
  const std::size_t every = o_.malformed_fraction > 0 ? static_cast<std::size_t>(1.0 / o_.malformed_fraction) : 0;
  ros::WallRate r(o_.rate);
  for (std::size_t i = 0; ros::ok() && i < total; ++i)
  {
    measuring_ = i >= warm;
    if (pid_ > 0 && (i == warm || i == warm + measured / 2))
    {
      usage_.push_back(rssAndThreads(pid_));
    }
    // Each pose held for 3 frames (about 30 Hz of motion at 100 Hz), the sequence played forth and back so
    // the marker never jumps: what is measured is tracking, as on a robot.
    const std::size_t n = left_.size(), period = 2 * n - 2, step = (i / 3) % period;
    const std::size_t k = step < n ? step : period - step;
    std_msgs::Header h;
    h.stamp = ros::Time::now();
    h.frame_id = "bench_left_optical";
    h.seq = static_cast<std::uint32_t>(i);
    const auto li = boost::make_shared<sensor_msgs::CameraInfo>(left_info_);
    const auto ri = boost::make_shared<sensor_msgs::CameraInfo>(right_info_);
    li->header = ri->header = h;
    const sensor_msgs::ImagePtr l = freeCopy(left_[k]), rr = freeCopy(right_[k]);
    l->header = rr->header = h;
    if (o_.soak_frames > 0 && measuring_ && every > 0 && (i - warm) % every == every / 2)
    {
      const auto bad = boost::make_shared<sensor_msgs::Image>(*l);
      malform(static_cast<int>(malformed_++), *bad, *li);
      pl_.publish(bad);
    }
    else
    {
      pl_.publish(l);
    }
    pr_.publish(rr);
    cl_.publish(li);
    cr_.publish(ri);
    sent_ += measuring_;
    r.sleep();
  }
  const ros::WallTime drain = ros::WallTime::now() + ros::WallDuration(0.5);
  while (ros::WallTime::now() < drain)
  {
    ros::WallDuration(0.005).sleep();
  }
  if (pid_ > 0)
  {
    usage_.push_back(rssAndThreads(pid_));
  }
  measuring_ = false;
}

std::string BenchDriver::report() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  const auto pct = [&](double q) { return percentile(latency_ms_, q); };
  char buf[512];
  std::ostringstream out;
  std::snprintf(buf, sizeof buf,
                "input_rate_hz: %.1f\nin_process: %s\nsent: %zu\nposes: %zu\nreceived_fraction: %.3f\n"
                "latency_ms_median: %.2f\nlatency_ms_p99: %.2f\nimage_copies: %zu\n",
                o_.rate, in_process_ ? "true" : "false", sent_, received_,
                sent_ ? static_cast<double>(received_) / sent_ : 0.0, pct(0.5), pct(0.99), copies_);
  out << buf;
  if (!connected_)
  {
    out << "connected: false  # the node did not subscribe to " << o_.camera << " or publish " << o_.pose_topic
        << " within " << o_.wait_for_node << " s\n";
  }
  if (debug_sub_)
  {
    out << "debug_images: " << debug_images_ << "\n";
  }
  if (o_.soak_frames > 0)
  {
    std::snprintf(buf, sizeof buf,
                  "malformed_sent: %zu\nestimates: %zu\nprocessed_fraction: %.3f\nerrors_reported: %zu\n", malformed_,
                  estimates_, sent_ ? static_cast<double>(estimates_) / sent_ : 0.0, errors_);
    out << buf;
    const char* when[3] = {"start", "middle", "end"};
    for (std::size_t i = 0; i < usage_.size() && i < 3; ++i)
    {
      out << "node_rss_kb_" << when[i] << ": " << usage_[i].first << "\nnode_threads_" << when[i] << ": "
          << usage_[i].second << "\n";
    }
    if (pid_ <= 0)
    {
      out << "node_rss_kb_start: nan  # the pid of " << o_.node << " is unknown\n";
    }
  }
  return out.str();
}

bool BenchDriver::writeReport(const std::string& path, const std::string& report)
{
  std::ofstream out(path);
  out << report;
  return static_cast<bool>(out);
}
}  // namespace stereo_ga_pose
