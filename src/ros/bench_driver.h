// The load generator behind node_bench, as a process (node_bench) and as a nodelet in the estimator's manager
// (stereo_ga_pose/NodeBenchNodelet): rendered 640x480 stereo pairs stamped now, sent at a fixed rate, and what
// came back (poses, latency from publication to pose receipt, soak counters).
#pragma once

#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <atomic>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace stereo_ga_pose
{
class BenchDriver
{
 public:
  struct Options
  {
    double rate = 100.0;     // frames per second sent
    double duration = 10.0;  // seconds measured (after one second of warm-up)
    int soak_frames = 0;     // > 0: soak mode, this many frames, some malformed
    double malformed_fraction = 0.01;
    std::string camera = "/bench";         // namespace of left/ and right/ image_rect_color + camera_info
    std::string node = "/stereo_ga_pose";  // the estimator's name (its pose, estimate, debug_image)
    std::string pose_topic;                // empty: <node>/pose
    bool debug_subscriber = false;         // also watch <node>/debug_image
    double wait_for_node = 10.0;           // seconds to wait for the node's subscriptions

    // ~rate, ~duration, ~soak_frames, ~malformed_fraction, ~camera, ~node, ~pose_topic, ~debug_subscriber,
    // ~wait_for_node; throws std::invalid_argument naming the parameter on a bad value.
    static Options fromParams(const ros::NodeHandle& pnh);
  };

  // Renders the frames (about a second) and opens the topics on nh. `in_process`: the node shares this
  // process (a nodelet in its manager), so messages go by pointer and are never changed while the node may
  // hold one; the node's process id is then this one.
  BenchDriver(ros::NodeHandle nh, const Options& options, bool in_process);

  // Sends the frames and waits for the stragglers; blocking. Callbacks must be served by a spinner on nh's
  // queue meanwhile.
  void run();

  // What run() measured, as "key: value" lines (YAML).
  std::string report() const;

  // Writes `report` to `path` (the ~report_file parameter); false when it cannot.
  static bool writeReport(const std::string& path, const std::string& report);

 private:
  sensor_msgs::ImagePtr freeCopy(std::vector<sensor_msgs::ImagePtr>& pool);
  int nodePid() const;

  ros::NodeHandle nh_;
  Options o_;
  bool in_process_;
  // Per rendered pose: the copies of its left and right message. A copy goes out again only when no one
  // else holds it (use_count 1), so a subscriber in this process never sees its header change.
  std::vector<std::vector<sensor_msgs::ImagePtr>> left_, right_;
  sensor_msgs::CameraInfo left_info_, right_info_;
  ros::Publisher pl_, pr_, cl_, cr_;
  ros::Subscriber pose_sub_, estimate_sub_, debug_sub_;

  mutable std::mutex mutex_;  // the callbacks run on the spinner's thread, so arrival times are exact
  std::atomic<bool> measuring_{false};
  std::vector<double> latency_ms_;
  std::size_t received_ = 0, estimates_ = 0, errors_ = 0, debug_images_ = 0;
  std::size_t sent_ = 0, malformed_ = 0, copies_ = 0;
  bool connected_ = false;
  int pid_ = -1;
  std::vector<std::pair<long, long>> usage_;  // the node's (RSS kB, threads) at start, middle, end
};
}  // namespace stereo_ga_pose
