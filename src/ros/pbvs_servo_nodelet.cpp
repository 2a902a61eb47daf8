// The ROS 1 shell around the core's PbvsController. Eye-in-hand (~mode: eye_in_hand): the marker's pose in, the
// camera's twist out. Eye-to-hand: the tool marker's and the target's poses (same stamp, the camera frame) in, the
// tool's twist out, in the camera's axes. It converts and forwards only: parameters (servo_parameters.h), the enable
// service, live gains (dynamic_reconfigure), the twist into ~output_frame through tf, ~state and /diagnostics. It
// starts disabled; a stale or bad pose sends one zero twist and then nothing.
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <std_srvs/SetBool.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <chrono>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>

#include "servo_parameters.h"
#include "stereo_ga_pose/ServoState.h"
#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
class PbvsServoNodelet : public nodelet::Nodelet
{
 private:
  void onInit() override;
  void poseCallback(const geometry_msgs::PoseStampedConstPtr& msg);
  /// Eye-to-hand: the tool marker's and the target's poses of one frame.
  void pairCallback(const geometry_msgs::PoseStampedConstPtr& tool, const geometry_msgs::PoseStampedConstPtr& target);
  /// Takes the pose's frame as the camera frame (warning when it changes).
  void noteFrame(const std::string& frame_id);
  bool enableCallback(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res);
  void reconfigure(ServoConfig& config, uint32_t level);
  void tick(const ros::TimerEvent&);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);
  /// Sends what the controller decided: the twist when it must go out, the state always.
  void emit(const ServoOutput& out, const ros::Time& stamp);
  /// The twist in ~output_frame (rotated from the camera frame through tf); false when tf cannot say.
  bool toOutputFrame(const Eigen::Matrix<double, 6, 1>& twist, const ros::Time& stamp,
                     geometry_msgs::TwistStamped* msg);

  std::mutex mutex_;  // pose callback, timer, services, reconfigure, diagnostics
  ros::NodeHandle nh_, pnh_;
  ros::Subscriber pose_sub_;
  bool eye_to_hand_ = false;
  message_filters::Subscriber<geometry_msgs::PoseStamped> tool_sub_, target_sub_;
  using PairSync = message_filters::TimeSynchronizer<geometry_msgs::PoseStamped, geometry_msgs::PoseStamped>;
  std::unique_ptr<PairSync> pair_sync_;
  ros::Publisher cmd_pub_, state_pub_;
  ros::ServiceServer enable_srv_;
  ros::Timer tick_timer_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<dynamic_reconfigure::Server<ServoConfig>> reconfigure_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;

  std::unique_ptr<PbvsController> controller_;
  std::string param_error_;  // non-empty: the parameters are bad and the servo stays disabled
  std::string output_frame_;
  std::string camera_frame_;  // the pose's frame, where the twist is computed
  std::string tf_error_;
  geometry_msgs::Twist last_command_;
  ros::Time last_state_stamp_;
  long poses_ = 0, commands_ = 0, stops_ = 0;
  double update_us_ = 0.0;
};

namespace
{
geometry_msgs::Twist toTwist(const Eigen::Matrix<double, 6, 1>& v)
{
  geometry_msgs::Twist t;
  t.linear.x = v[0];
  t.linear.y = v[1];
  t.linear.z = v[2];
  t.angular.x = v[3];
  t.angular.y = v[4];
  t.angular.z = v[5];
  return t;
}

double nowSeconds() { return ros::Time::now().toSec(); }

Pose toPose(const geometry_msgs::Pose& m)
{
  Pose p;
  p.t = Eigen::Vector3d(m.position.x, m.position.y, m.position.z);
  p.q = Eigen::Quaterniond(m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z);
  return p;
}
}  // namespace

void PbvsServoNodelet::onInit()
{
  nh_ = getNodeHandle();
  pnh_ = getPrivateNodeHandle();
  ServoParams params;
  try
  {
    params = readServoParams(pnh_);
  }
  catch (const ConfigError& e)
  {
    param_error_ = e.what();
    NODELET_ERROR("%s: the servo stays disabled until the parameters are fixed", param_error_.c_str());
    params = ServoParams();
    params.desired = ServoParams::defaultDesired();
  }
  std::string mode;
  eye_to_hand_ = params.eye_to_hand || (pnh_.getParam("mode", mode) && mode == "eye_to_hand");
  controller_ = std::make_unique<PbvsController>(params);
  output_frame_ = pnh_.param<std::string>("output_frame", "");
  const bool start_enabled = pnh_.param("start_enabled", false);

  tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh_);
  cmd_pub_ = pnh_.advertise<geometry_msgs::TwistStamped>("cmd_vel", 10);
  state_pub_ = pnh_.advertise<ServoState>("state", 10);
  enable_srv_ = pnh_.advertiseService("enable", &PbvsServoNodelet::enableCallback, this);

  updater_ = std::make_unique<diagnostic_updater::Updater>(nh_, pnh_, getName());
  updater_->setHardwareID("pbvs_servo");
  updater_->add("servo", this, &PbvsServoNodelet::diagnose);
  // diagnostic_updater rate-limits on ROS time, which stops or jumps under /use_sim_time: a wall timer forces it.
  diag_timer_ =
      nh_.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });

  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<ServoConfig>>(reconfigure_mutex_, pnh_);
  reconfigure_->updateConfig(toServoConfig(params));
  reconfigure_->setCallback([this](ServoConfig& c, uint32_t level) { reconfigure(c, level); });

  std::string inputs;
  if (eye_to_hand_)
  {
    // Both poses of one frame carry its stamp: an exact-time pair, so a frame where either marker is missing
    // gives no command (and the pose timeout stops the servo).
    tool_sub_.subscribe(nh_, "tool_pose", 5);
    target_sub_.subscribe(nh_, "target_pose", 5);
    pair_sync_ = std::make_unique<PairSync>(tool_sub_, target_sub_, 10);
    pair_sync_->registerCallback(
        boost::bind(&PbvsServoNodelet::pairCallback, this, boost::placeholders::_1, boost::placeholders::_2));
    inputs = "eye-to-hand, " + tool_sub_.getTopic() + " and " + target_sub_.getTopic();
  }
  else
  {
    pose_sub_ = nh_.subscribe("pose", 5, &PbvsServoNodelet::poseCallback, this);
    inputs = pose_sub_.getTopic();
  }
  tick_timer_ = nh_.createTimer(ros::Duration(0.02), &PbvsServoNodelet::tick, this);
  if (start_enabled)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (param_error_.empty())
    {
      emit(controller_->setEnabled(true, nowSeconds()), ros::Time::now());
      NODELET_WARN("~start_enabled is true: the servo is enabled and will command the robot on the first pose");
    }
  }
  if (!param_error_.empty())
  {
    // No goal to report: the one in the controller is a placeholder that the servo never drives to.
    NODELET_ERROR("servo NOT ready on %s -> %s: %s; fix the parameters and restart", inputs.c_str(),
                  cmd_pub_.getTopic().c_str(), param_error_.c_str());
    return;
  }
  NODELET_INFO("servo ready (%s) on %s -> %s; desired %s at [%.3f %.3f %.3f] m; enable with %s",
               controller_->enabled() ? "ENABLED" : "disabled", inputs.c_str(), cmd_pub_.getTopic().c_str(),
               eye_to_hand_ ? "target in the tool's frame" : "marker", params.desired.t.x(), params.desired.t.y(),
               params.desired.t.z(), enable_srv_.getService().c_str());
}

void PbvsServoNodelet::poseCallback(const geometry_msgs::PoseStampedConstPtr& msg)
{
  std::lock_guard<std::mutex> lock(mutex_);
  ++poses_;
  noteFrame(msg->header.frame_id);
  const auto t0 = std::chrono::steady_clock::now();
  const ServoOutput out = controller_->update(toPose(msg->pose), msg->header.stamp.toSec(), nowSeconds());
  update_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  emit(out, msg->header.stamp);
}

void PbvsServoNodelet::noteFrame(const std::string& frame_id)
{
  if (!frame_id.empty() && frame_id != camera_frame_)
  {
    if (!camera_frame_.empty())
    {
      NODELET_WARN("the pose's frame changed from '%s' to '%.64s'", camera_frame_.c_str(), frame_id.c_str());
    }
    camera_frame_ = frame_id.substr(0, 256);
  }
}

void PbvsServoNodelet::pairCallback(const geometry_msgs::PoseStampedConstPtr& tool,
                                    const geometry_msgs::PoseStampedConstPtr& target)
{
  std::lock_guard<std::mutex> lock(mutex_);
  ++poses_;
  noteFrame(tool->header.frame_id);
  const Pose cMt = toPose(tool->pose), cMo = toPose(target->pose);
  const bool same_frame = tool->header.frame_id == target->header.frame_id;
  // Two frames would need tf between them at the stamp; a fixed camera gives both in its own: refuse the pair
  // (the controller stops on a non-finite pose) and say why.
  const auto t0 = std::chrono::steady_clock::now();
  ServoOutput out = controller_->update(same_frame ? relativePose(cMt, cMo) : Pose{Eigen::Vector3d::Constant(NAN), {}},
                                        tool->header.stamp.toSec(), nowSeconds());
  if (!same_frame)
  {
    out.reason = "tool_pose is in '" + tool->header.frame_id.substr(0, 64) + "', target_pose in '" +
                 target->header.frame_id.substr(0, 64) + "': both must be in the camera's frame";
    NODELET_ERROR_THROTTLE(1.0, "%s", out.reason.c_str());
  }
  else if (out.publish && !out.twist.isZero(0.0))
  {
    out.twist = rotateTwist(cMt.q, out.twist);  // the tool's twist, from its own axes into the camera's
  }
  update_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  emit(out, tool->header.stamp);
}

void PbvsServoNodelet::tick(const ros::TimerEvent&)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const ServoStateWord before = controller_->last().state;
  const ServoOutput out = controller_->tick(nowSeconds());
  // The state at 10 Hz while nothing happens, and at once when it changes.
  const ros::Time now = ros::Time::now();
  if (out.publish || out.state != before || now < last_state_stamp_ || (now - last_state_stamp_).toSec() >= 0.1)
  {
    emit(out, now);
  }
}

bool PbvsServoNodelet::enableCallback(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (req.data && !param_error_.empty())
  {
    res.success = false;
    res.message = "not enabled: " + param_error_;
    return true;
  }
  const ServoOutput out = controller_->setEnabled(req.data, nowSeconds());
  emit(out, ros::Time::now());
  res.success = true;
  // Disabling always ends in `disabled`; enabling says where the servo stands now (servoing, or lost and why).
  res.message = req.data ? std::string("enabled, state ") + toString(out.state) : std::string("disabled");
  if (!out.reason.empty() && req.data)
  {
    res.message += ": " + out.reason;
  }
  NODELET_INFO("servo %s", res.message.c_str());
  return true;
}

void PbvsServoNodelet::reconfigure(ServoConfig& config, uint32_t)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const ServoParams next = fromServoConfig(config, controller_->params());
  try
  {
    controller_->setParams(next);  // a start-up parameter error still holds: it needs a restart
  }
  catch (const ConfigError& e)
  {
    // Refused: the servo stops, and the reply carries the values in force.
    NODELET_ERROR("reconfigure refused, servo disabled: %s", e.what());
    emit(controller_->setEnabled(false, nowSeconds()), ros::Time::now());
    config = toServoConfig(controller_->params());
  }
}

bool PbvsServoNodelet::toOutputFrame(const Eigen::Matrix<double, 6, 1>& twist, const ros::Time& stamp,
                                     geometry_msgs::TwistStamped* msg)
{
  msg->header.stamp = stamp;
  msg->header.frame_id = camera_frame_;
  msg->twist = toTwist(twist);
  if (output_frame_.empty() || output_frame_ == camera_frame_ || twist.isZero(0.0))
  {
    if (!output_frame_.empty())
    {
      msg->header.frame_id = output_frame_;
    }
    return true;
  }
  geometry_msgs::TransformStamped T;
  try
  {
    T = tf_buffer_->lookupTransform(output_frame_, camera_frame_, stamp, ros::Duration(0.0));
  }
  catch (const tf2::TransformException&)
  {
    try
    {
      T = tf_buffer_->lookupTransform(output_frame_, camera_frame_, ros::Time(0));
    }
    catch (const tf2::TransformException& e)
    {
      tf_error_ = std::string("no tf from '") + camera_frame_ + "' to ~output_frame '" + output_frame_ +
                  "': " + std::string(e.what()).substr(0, 200);
      return false;
    }
  }
  const auto& r = T.transform.rotation;
  const Eigen::Quaterniond q(r.w, r.x, r.y, r.z);
  if (!q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 0.01)
  {
    tf_error_ = "the tf from '" + camera_frame_ + "' to '" + output_frame_ + "' has no valid rotation";
    return false;
  }
  // The same velocity (of the camera's origin, or the tool's) expressed in the output frame's axes.
  msg->header.frame_id = output_frame_;
  msg->twist = toTwist(rotateTwist(q, twist));
  tf_error_.clear();
  return true;
}

void PbvsServoNodelet::emit(const ServoOutput& out, const ros::Time& stamp)
{
  ServoOutput sent = out;
  if (out.publish)
  {
    geometry_msgs::TwistStamped cmd;
    if (!toOutputFrame(out.twist, stamp, &cmd))
    {
      // No way to say the twist in the robot's frame: stop (a zero twist means the same in every frame).
      NODELET_ERROR_THROTTLE(1.0, "%s: sending a zero twist", tf_error_.c_str());
      cmd.header.frame_id = output_frame_;
      cmd.twist = geometry_msgs::Twist();
      sent.twist.setZero();
      sent.reason = tf_error_;
    }
    cmd_pub_.publish(cmd);
    last_command_ = toTwist(sent.twist);
    ++commands_;
    if (sent.twist.isZero(0.0))
    {
      ++stops_;
    }
  }
  else if (out.state == ServoStateWord::Disabled || out.state == ServoStateWord::Lost)
  {
    last_command_ = geometry_msgs::Twist();
  }
  ServoState s;
  s.header.stamp = stamp;
  s.header.frame_id = camera_frame_;
  s.state = toString(sent.state);
  s.enabled = sent.enabled;
  s.pose_fresh = sent.pose_fresh;
  s.translation_error = sent.translation_error_m;
  s.rotation_error = sent.rotation_error_rad;
  s.command = last_command_;
  s.saturated = sent.saturated;
  s.reason = param_error_.empty() ? sent.reason : param_error_;
  state_pub_.publish(s);
  last_state_stamp_ = ros::Time::now();
}

void PbvsServoNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const ServoOutput& o = controller_->last();
  if (!param_error_.empty())
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "bad parameters: " + param_error_);
  }
  else if (!tf_error_.empty())
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, tf_error_);
  }
  else if (o.state == ServoStateWord::Lost)
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "lost: " + o.reason);
  }
  else
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK, toString(o.state));
  }
  stat.add("mode", eye_to_hand_ ? "eye_to_hand" : "eye_in_hand");
  stat.add("state", toString(o.state));
  stat.add("enabled", controller_->enabled());
  stat.add("translation error (m)", o.translation_error_m);
  stat.add("rotation error (rad)", o.rotation_error_rad);
  stat.add("saturated", o.saturated);
  stat.add("poses received", poses_);
  stat.add("commands sent", commands_);
  stat.add("zero twists sent (stops)", stops_);
  stat.add("last update (us)", update_us_);
  stat.add("output frame", output_frame_.empty() ? camera_frame_ + " (the pose's)" : output_frame_);
}

}  // namespace stereo_ga_pose

PLUGINLIB_EXPORT_CLASS(stereo_ga_pose::PbvsServoNodelet, nodelet::Nodelet)
