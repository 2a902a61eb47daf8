#include "node_diagnostics.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include "stereo_ga_pose/core/statistics.h"

namespace stereo_ga_pose
{
NodeDiagnostics::NodeDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name,
                                 std::function<NodeState()> snapshot)
    : snapshot_(std::move(snapshot)),
      updater_(nh, pnh, name),
      rate_(diagnostic_updater::FrequencyStatusParam(&min_hz_, &max_hz_, 0.1, 10), "processed frames rate"),
      stamps_(diagnostic_updater::TimeStampStatusParam(-1.0, 5.0), "image stamp delay")
{
  updater_.setHardwareID("stereo_ga_pose");
  updater_.add("pose estimation", this, &NodeDiagnostics::run);
  updater_.add(rate_);
  updater_.add(stamps_);
  // Wall time: Updater::update() rate-limits on ROS time, which stops when a looped bag jumps back.
  timer_ = nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) { updater_.force_update(); });
}

void NodeDiagnostics::frameDone(const ros::Time& stamp, double compute_ms)
{
  rate_.tick();
  stamps_.tick(stamp);
  std::lock_guard<std::mutex> lock(mutex_);
  compute_ms_.push_back(compute_ms);
  while (compute_ms_.size() > 300)
  {
    compute_ms_.pop_front();
  }
}

void NodeDiagnostics::run(diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  const NodeState s = snapshot_();
  std::vector<double> ms;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ms.assign(compute_ms_.begin(), compute_ms_.end());
  }
  const std::uint64_t inputs = s.left_in + s.right_in;
  const bool inputs_flowing = inputs > inputs_at_last_;
  const bool frames_flowing = s.frames > frames_at_last_;
  // Over capacity: left images arrive faster than stereo frames are processed (the queues drop the rest).
  const ros::WallTime now = ros::WallTime::now();
  const double dt = std::max(1e-3, (now - last_run_).toSec());
  const double input_hz = static_cast<double>(s.left_in - left_at_last_) / dt;
  const double processed_hz = static_cast<double>(s.frames - frames_at_last_) / dt;
  const double median_ms = median(ms);
  const bool over_capacity = frames_flowing && input_hz > 5.0 && processed_hz < 0.9 * input_hz;
  last_run_ = now;
  left_at_last_ = s.left_in;
  inputs_at_last_ = inputs;
  frames_at_last_ = s.frames;
  const bool recent_error = !s.last_error.empty() && (ros::WallTime::now() - s.last_error_time).toSec() < 2.0;
  using diagnostic_msgs::DiagnosticStatus;
  if (!s.init_error.empty())
  {
    stat.summary(DiagnosticStatus::ERROR, "not estimating: " + s.init_error);
  }
  else if (recent_error)
  {
    stat.summary(DiagnosticStatus::ERROR, "bad input: " + s.last_error);
  }
  else if (inputs_flowing && !frames_flowing)
  {
    stat.summary(DiagnosticStatus::WARN,
                 "images arrive but never synchronize: left, right and camera_info stamps must match exactly "
                 "(or set approximate_sync: true)");
    ROS_WARN_THROTTLE(2.0, "images arrive on %s and %s but the four stereo topics never synchronize",
                      s.left_topic.c_str(), s.right_topic.c_str());
  }
  else if (s.frames == 0)
  {
    stat.summary(DiagnosticStatus::WARN, "no input yet on " + s.left_topic);
  }
  else if (over_capacity)
  {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "over capacity: %.0f of %.0f Hz input processed, the rest dropped (processing median %.2f ms "
                  "sustains about %.0f Hz on this machine)",
                  processed_hz, input_hz, median_ms, median_ms > 0.0 ? 1000.0 / median_ms : 0.0);
    stat.summary(DiagnosticStatus::WARN, buf);
  }
  else if (!s.last_valid)
  {
    stat.summary(DiagnosticStatus::WARN, s.last_stop == "budget"
                                             ? "target not found within ga.max_frame_ms (search cut at the budget)"
                                             : "target not found (fitness below min_fitness)");
  }
  else
  {
    stat.summary(DiagnosticStatus::OK, s.last_tracked ? "tracking" : "found");
  }
  stat.add("left images received", s.left_in);
  stat.add("right images received", s.right_in);
  stat.add("frames processed", s.frames);
  stat.add("valid estimates", s.valid);
  stat.add("input rate (Hz)", input_hz);
  stat.add("processed rate (Hz)", processed_hz);
  stat.add("processing time median (ms)", median_ms);
  stat.add("processing time p99 (ms)", percentile(ms, 0.99));
  stat.add("fitness", s.last_fitness);
  stat.add("search stopped by", s.last_stop);
  stat.add("tracking", s.tracking_enabled ? (s.last_tracked ? "locked" : "searching") : "off");
  stat.add("backend", s.backend);
  stat.add("backend reason", s.backend_reason);
  stat.add("debug image", s.debug_active ? "on" : "off");
  stat.add("last error", s.last_error);
}

}  // namespace stereo_ga_pose
