// The nodelet's diagnostics through diagnostic_updater: the processed-frame rate (FrequencyStatus), the image
// stamp delay (TimeStampStatus) and the estimator's own status. Published from a wall-time timer with
// force_update(), so a looped bag (sim time jumping back) keeps its diagnostics.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <ros/ros.h>

#include <deque>
#include <functional>
#include <mutex>
#include <string>

namespace stereo_ga_pose
{
/// What the node knows about its state, filled by the nodelet under its own lock.
struct NodeState
{
  std::string init_error;  // the node cannot estimate at all (bad model or parameters)
  std::string last_error;  // the latest bad input, with its topic
  ros::WallTime last_error_time;
  std::string left_topic, right_topic;
  std::uint64_t left_in = 0, right_in = 0, frames = 0, valid = 0;
  bool have_estimate = false, last_valid = false, last_tracked = false, tracking_enabled = false;
  double last_fitness = 0.0;
  std::string last_stop;  // why the last search ended (stopReasonName)
  std::string backend, backend_reason;
  bool debug_active = false;
};

class NodeDiagnostics
{
 public:
  /// `snapshot` is called from the timer thread and must copy the state under the nodelet's lock.
  NodeDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name,
                  std::function<NodeState()> snapshot);
  /// One processed frame: its stamp, wall time spent on it and delay from stamp to result.
  void frameDone(const ros::Time& stamp, double compute_ms);

 private:
  void run(diagnostic_updater::DiagnosticStatusWrapper& stat);

  std::function<NodeState()> snapshot_;
  double min_hz_ = 0.5, max_hz_ = 10000.0;
  diagnostic_updater::Updater updater_;
  diagnostic_updater::FrequencyStatus rate_;
  diagnostic_updater::TimeStampStatus stamps_;
  std::mutex mutex_;
  std::deque<double> compute_ms_;
  std::uint64_t inputs_at_last_ = 0, frames_at_last_ = 0, left_at_last_ = 0;
  ros::WallTime last_run_ = ros::WallTime::now();
  ros::WallTimer timer_;
};

}  // namespace stereo_ga_pose
