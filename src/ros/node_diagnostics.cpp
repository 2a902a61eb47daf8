#include "node_diagnostics.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include "stereo_ga_pose/core/statistics.h"

namespace stereo_ga_pose
{
namespace
{
std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0)
{
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}
/// The last estimate's summary: OK "tracking" or "found" when valid, else WARN `not_found` with why the search ended.
void summarizeLast(diagnostic_updater::DiagnosticStatusWrapper& stat, const std::string& not_found, bool valid,
                   bool tracked, const std::string& stop)
{
  using diagnostic_msgs::DiagnosticStatus;
  if (!valid)
  {
    stat.summary(DiagnosticStatus::WARN,
                 not_found + (stop == "budget" ? " within ga.max_frame_ms (search cut at the budget)"
                                               : " (fitness below min_fitness)"));
  }
  else
  {
    stat.summary(DiagnosticStatus::OK, tracked ? "tracking" : "found");
  }
}
/// The "tracking" field: off, or whether the last frame held the track.
const char* trackingWord(bool enabled, bool tracked) { return enabled ? (tracked ? "locked" : "searching") : "off"; }
}  // namespace

NodeDiagnostics::NodeDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& name, double expected_hz,
                                 std::function<NodeState()> snapshot, const std::vector<std::string>& models)
    : snapshot_(std::move(snapshot)),
      expected_hz_(expected_hz),
      updater_(nh, pnh, name),
      stamps_(diagnostic_updater::TimeStampStatusParam(-1.0, 5.0), "image stamp delay")
{
  updater_.setHardwareID("stereo_ga_pose");
  updater_.add("pose estimation", this, &NodeDiagnostics::run);
  updater_.add("processed frames rate", this, &NodeDiagnostics::runRate);
  updater_.add(stamps_);
  for (std::size_t i = 0; models.size() > 1 && i < models.size(); ++i)
  {
    updater_.add("pose estimation: " + models[i],
                 [this, i](diagnostic_updater::DiagnosticStatusWrapper& stat) { runModel(i, stat); });
  }
  // Wall time: Updater::update() rate-limits on ROS time, which stops when a looped bag jumps back.
  timer_ = nh.createWallTimer(ros::WallDuration(0.5),
                              [this](const ros::WallTimerEvent&)
                              {
                                sample();
                                updater_.force_update();
                              });
}

double NodeDiagnostics::staleAfterS(double expected_hz, double input_hz)
{
  // Five frame periods of the expected (or last seen) rate, and never under a second: a slow camera is not stale.
  const double hz = expected_hz > 0.0 ? expected_hz : input_hz;
  return std::max(1.0, hz > 0.0 ? 5.0 / hz : 0.0);
}

void NodeDiagnostics::frameDone(const ros::Time& stamp, double compute_ms)
{
  const ros::Time now = ros::Time::now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (!last_ros_now_.isZero() && now < last_ros_now_)
  {
    // ROS time went back (a looped bag, a restarted simulator): frames stamped before the jump are not "in the
    // future"; the stamp check starts over a second later.
    jump_time_ = ros::WallTime::now();
    ++time_jumps_;
  }
  last_ros_now_ = now;
  if (jump_time_.isZero() || (ros::WallTime::now() - jump_time_).toSec() > 1.0)
  {
    stamps_.tick(stamp);
  }
  busy_ms_ += compute_ms;
  compute_ms_.push_back(compute_ms);
  while (compute_ms_.size() > 300)
  {
    compute_ms_.pop_front();
  }
}

void NodeDiagnostics::sample()
{
  state_ = snapshot_();
  Sample s;
  s.t = ros::WallTime::now();
  s.left_in = state_.left_in;
  s.frames = state_.frames;
  s.budget_cut = state_.budget_cut;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s.busy_ms = busy_ms_;
  }
  if (!window_.empty())
  {
    if (s.left_in != window_.back().left_in)
    {
      last_input_change_ = s.t;
    }
    if (s.frames != window_.back().frames)
    {
      last_frame_change_ = s.t;
    }
  }
  window_.push_back(s);
  while (window_.size() > 2 && (s.t - window_[1].t).toSec() >= kWindowS)
  {
    window_.pop_front();
  }
  const Sample& first = window_.front();
  RateWindow r;
  r.seconds = (s.t - first.t).toSec();
  const double dt = std::max(1e-3, r.seconds);
  r.input_hz = static_cast<double>(s.left_in - first.left_in) / dt;
  r.processed_hz = static_cast<double>(s.frames - first.frames) / dt;
  r.busy_share = std::min(1.0, (s.busy_ms - first.busy_ms) / (dt * 1000.0));
  const double in = static_cast<double>(s.left_in - first.left_in), done = static_cast<double>(s.frames - first.frames);
  r.dropped_share = in > 0.0 ? std::clamp(1.0 - done / in, 0.0, 1.0) : 0.0;
  r.cut_share = done > 0.0 ? static_cast<double>(s.budget_cut - first.budget_cut) / done : 0.0;
  r.frames_flowing = s.frames > first.frames;
  r.since_input_s = (s.t - last_input_change_).toSec();
  r.since_frame_s = (s.t - last_frame_change_).toSec();
  if (r.since_input_s < 0.75)
  {
    flowing_input_hz_ = r.input_hz;  // the input's rate while it flows: staleness is judged against it
  }
  rates_ = r;
}

void NodeDiagnostics::run(diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  const NodeState& s = state_;
  const RateWindow& r = rates_;
  std::vector<double> ms;
  std::uint64_t jumps = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ms.assign(compute_ms_.begin(), compute_ms_.end());
    jumps = time_jumps_;
  }
  const double median_ms = median(ms);
  const double stale_s = staleAfterS(expected_hz_, flowing_input_hz_);
  // Over capacity: left images arrive faster than stereo frames are processed (the queues drop the rest). Over a
  // window of several seconds, so one frame still in flight does not count.
  const bool over_capacity =
      r.frames_flowing && r.seconds >= 1.0 && r.input_hz > 5.0 && r.processed_hz < 0.9 * r.input_hz;
  const ros::WallTime now = ros::WallTime::now();
  const bool recent_error = !s.last_error.empty() && (now - s.last_error_time).toSec() < 2.0;
  using diagnostic_msgs::DiagnosticStatus;
  if (!s.init_error.empty())
  {
    stat.summary(DiagnosticStatus::ERROR, "not estimating: " + s.init_error);
  }
  else if (recent_error)
  {
    stat.summary(DiagnosticStatus::ERROR, "bad input: " + s.last_error);
  }
  else if (!s.reconfigure_error.empty() && (now - s.reconfigure_error_time).toSec() < 30.0)
  {
    stat.summary(DiagnosticStatus::WARN, "reconfigure refused (the other fields applied): " + s.reconfigure_error);
  }
  else if (s.left_in + s.right_in == 0)
  {
    stat.summary(DiagnosticStatus::WARN, "no input yet on " + s.left_topic);
  }
  else if (r.since_input_s > stale_s && r.since_frame_s > stale_s)
  {
    stat.summary(DiagnosticStatus::WARN, format("no images for %.1f s", r.since_input_s) + " on " + s.left_topic +
                                             " (last pose " + (s.last_valid ? "valid" : "not found") + ")");
  }
  else if (r.since_input_s < 1.0 && r.since_frame_s >= 1.0)
  {
    stat.summary(DiagnosticStatus::WARN,
                 format("images arrive but never synchronize (no stereo frame for %.1f s): left, right and "
                        "camera_info stamps must match exactly (or set approximate_sync: true)",
                        r.since_frame_s));
    ROS_WARN_THROTTLE(2.0, "images arrive on %s and %s but the four stereo topics never synchronize",
                      s.left_topic.c_str(), s.right_topic.c_str());
  }
  else if (s.frames == 0)
  {
    stat.summary(DiagnosticStatus::WARN, "images arrive on " + s.left_topic + ", no stereo frame yet");
  }
  else if (over_capacity)
  {
    // The estimator's busy share tells where the time goes: near 100 % the search is the bottleneck; well under,
    // receiving, decoding and synchronizing the messages are.
    stat.summary(DiagnosticStatus::WARN,
                 format("over capacity: %.0f of %.0f Hz input processed, the rest dropped (processing median %.2f ms",
                        r.processed_hz, r.input_hz, median_ms) +
                     format("; the estimator was busy %.0f %% of the last %.1f s", 100.0 * r.busy_share, r.seconds) +
                     (r.busy_share < 0.8 ? ": the messages' transport and sync are the bottleneck)" : ")"));
  }
  else if (s.models.size() > 1 && !s.last_valid)
  {
    std::string lost;
    for (const ModelState& m : s.models)
    {
      lost += m.last_valid ? "" : (lost.empty() ? "" : ", ") + m.frame_id;
    }
    stat.summary(DiagnosticStatus::WARN, "not found: " + lost + " (a status per model)");
  }
  else if (s.models.size() > 1)
  {
    stat.summary(DiagnosticStatus::OK, "all " + std::to_string(s.models.size()) + " models found");
  }
  else
  {
    summarizeLast(stat, "target not found", s.last_valid, s.last_tracked, s.last_stop);
  }
  stat.add("left images received", s.left_in);
  stat.add("right images received", s.right_in);
  stat.add("frames processed", s.frames);
  stat.add("valid estimates", s.valid);
  stat.add("input rate (Hz)", r.input_hz);
  stat.add("processed rate (Hz)", r.processed_hz);
  stat.add("rate window (s)", r.seconds);
  stat.add("estimator busy (%)", 100.0 * r.busy_share);
  stat.add("input dropped (%)", 100.0 * r.dropped_share);
  stat.add("frames cut by the budget (%)", 100.0 * r.cut_share);
  stat.add("frames cut by the budget", s.budget_cut);
  stat.add("seconds since the last image", r.since_input_s);
  stat.add("processing time median (ms)", median_ms);
  stat.add("processing time p99 (ms)", percentile(ms, 0.99));
  stat.add("fitness", s.last_fitness);
  stat.add("search stopped by", s.last_stop);
  stat.add("tracking", trackingWord(s.tracking_enabled, s.last_tracked));
  stat.add("backend", s.backend);
  stat.add("backend reason", s.backend_reason);
  stat.add("debug image", s.debug_active ? "on" : "off");
  stat.add("ROS time jumps back", jumps);
  stat.add("last error", s.last_error);
  stat.add("last refused reconfigure", s.reconfigure_error);
}

void NodeDiagnostics::runModel(std::size_t i, diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  using diagnostic_msgs::DiagnosticStatus;
  if (i >= state_.models.size())
  {
    stat.summary(DiagnosticStatus::ERROR, "no such model");
    return;
  }
  const ModelState& m = state_.models[i];
  if (!state_.init_error.empty())
  {
    stat.summary(DiagnosticStatus::ERROR, "not estimating: " + state_.init_error);
  }
  else if (!m.have_estimate)
  {
    stat.summary(DiagnosticStatus::WARN, "no estimate yet");
  }
  else
  {
    summarizeLast(stat, "not found", m.last_valid, m.last_tracked, m.last_stop);
  }
  stat.add("frame_id", m.frame_id);
  stat.add("valid estimates", m.valid);
  stat.add("fitness", m.last_fitness);
  stat.add("search stopped by", m.last_stop);
  stat.add("tracking", trackingWord(state_.tracking_enabled, m.last_tracked));
  stat.add("searched again without another model's balls", m.last_excluded ? "yes" : "no");
}

void NodeDiagnostics::runRate(diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  const RateWindow& r = rates_;
  const double stale_s = staleAfterS(expected_hz_, flowing_input_hz_);
  const double target = expected_hz_ > 0.0 ? expected_hz_ : r.input_hz;
  using diagnostic_msgs::DiagnosticStatus;
  if (state_.frames == 0)
  {
    stat.summary(DiagnosticStatus::WARN, "no frames processed yet");
  }
  else if (r.since_frame_s > stale_s)
  {
    stat.summary(DiagnosticStatus::WARN, format("no frames for %.1f s", r.since_frame_s));
  }
  else if (r.seconds < 1.0)
  {
    stat.summary(DiagnosticStatus::OK, "measuring");
  }
  else if (expected_hz_ > 0.0 && r.processed_hz < 0.9 * expected_hz_)
  {
    stat.summary(DiagnosticStatus::WARN,
                 format("%.1f Hz processed, below the expected %.1f Hz (~expected_rate; input %.1f Hz)", r.processed_hz,
                        expected_hz_, r.input_hz));
  }
  else if (expected_hz_ > 0.0 && r.processed_hz > 1.1 * expected_hz_)
  {
    stat.summary(DiagnosticStatus::WARN, format("%.1f Hz processed, above the expected %.1f Hz (~expected_rate)",
                                                r.processed_hz, expected_hz_));
  }
  else if (expected_hz_ <= 0.0 && r.processed_hz < 0.9 * r.input_hz)
  {
    stat.summary(DiagnosticStatus::WARN, format("%.1f of %.1f Hz input processed", r.processed_hz, r.input_hz));
  }
  else
  {
    stat.summary(DiagnosticStatus::OK, format("%.1f Hz", r.processed_hz));
  }
  stat.add("processed rate (Hz)", r.processed_hz);
  stat.add("input rate (Hz)", r.input_hz);
  stat.add("expected rate (Hz)", target);
  stat.add("expected from", expected_hz_ > 0.0 ? "~expected_rate" : "the input's rate");
  stat.add("window (s)", r.seconds);
}

}  // namespace stereo_ga_pose
