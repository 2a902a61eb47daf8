// The nodelet's diagnostics through diagnostic_updater: the estimator's status ("pose estimation"), the processed
// frame rate against the expected one ("processed frames rate") and the image stamp delay ("image stamp delay").
// Rates are counted on wall time over a sliding window of a few seconds, so sim time (a looped bag jumping back)
// never gives a negative or absurd rate; a jump back in ROS time restarts the stamp check. Published from a
// wall-time timer with force_update(). Nothing here waits on the estimator: the state is a copy taken under the
// nodelet's state lock.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <ros/ros.h>

#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace stereo_ga_pose
{
/// One model's latest result (a node with several models reports each on a line of its own).
struct ModelState
{
  std::string frame_id;
  std::uint64_t valid = 0;  // valid estimates so far
  bool have_estimate = false, last_valid = false, last_tracked = false, last_excluded = false;
  double last_fitness = 0.0;
  std::string last_stop;
};

/// What the node knows about its state, filled by the nodelet under its state lock.
struct NodeState
{
  std::string init_error;  // the node cannot estimate at all (bad model or parameters)
  std::string last_error;  // the latest bad input, with its topic
  ros::WallTime last_error_time;
  std::string reconfigure_error;  // the fields the latest refused reconfigure kept, and why
  ros::WallTime reconfigure_error_time;
  std::string left_topic, right_topic;
  std::uint64_t left_in = 0, right_in = 0, frames = 0, valid = 0;
  std::uint64_t budget_cut = 0;  // frames whose search ga.max_frame_ms cut (stop "budget")
  bool have_estimate = false, last_valid = false, last_tracked = false, tracking_enabled = false;
  double last_fitness = 0.0;
  std::string last_stop;  // why the last search ended (stopReasonName)
  std::string backend, backend_reason;
  bool debug_active = false;
  /// Per model, in the node's order; with one model its fields repeat the node's (last_valid, ...). With several,
  /// last_valid is true when every model's last estimate was valid and `valid` counts frames where all were.
  std::vector<ModelState> models;
};

/// The rates over the diagnostics window, from the counters and wall time alone.
struct RateWindow
{
  double seconds = 0.0;  // how long the window spans
  double input_hz = 0.0, processed_hz = 0.0;
  double busy_share = 0.0;     // share of the window spent in the frame callback
  double dropped_share = 0.0;  // share of the left images in the window that gave no processed frame
  double cut_share = 0.0;      // share of the window's processed frames that the budget cut
  double since_input_s = 0.0;  // wall time since the left image count last grew
  double since_frame_s = 0.0;  // ... since a stereo frame was last processed
  bool frames_flowing = false;
};

class NodeDiagnostics
{
 public:
  /// Window of the rates, seconds.
  static constexpr double kWindowS = 3.0;

  /// `snapshot` is called from the timer thread and copies the state under the nodelet's state lock.
  /// `expected_hz` (0: the input's own rate) is what the processed rate is held to. With more than one name in
  /// `models`, each model gets a status of its own, "pose estimation: <frame_id>".
  NodeDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name, double expected_hz,
                  std::function<NodeState()> snapshot, const std::vector<std::string>& models = {});
  /// One processed frame: its stamp and the wall time spent on it.
  void frameDone(const ros::Time& stamp, double compute_ms);

  /// How long without images before the node reports itself stale.
  static double staleAfterS(double expected_hz, double input_hz);

 private:
  struct Sample
  {
    ros::WallTime t;
    std::uint64_t left_in = 0, frames = 0, budget_cut = 0;
    double busy_ms = 0.0;
  };
  void sample();
  void run(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void runRate(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void runModel(std::size_t i, diagnostic_updater::DiagnosticStatusWrapper& stat);

  std::function<NodeState()> snapshot_;
  double expected_hz_;
  diagnostic_updater::Updater updater_;
  diagnostic_updater::TimeStampStatus stamps_;
  std::mutex mutex_;  // the fields below, shared with frameDone()
  std::deque<double> compute_ms_;
  double busy_ms_ = 0.0;
  ros::Time last_ros_now_;
  ros::WallTime jump_time_;
  std::uint64_t time_jumps_ = 0;
  // The timer thread's own:
  NodeState state_;
  std::deque<Sample> window_;
  ros::WallTime last_input_change_ = ros::WallTime::now(), last_frame_change_ = ros::WallTime::now();
  RateWindow rates_;
  double flowing_input_hz_ = 0.0;
  ros::WallTimer timer_;
};

}  // namespace stereo_ga_pose
