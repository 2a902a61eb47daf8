// The closed-loop stereo simulator's ROS shell: a ServoSimulator (the renderer moved by cmd_vel) published as a
// rectified stereo camera (left/right image_rect_color + camera_info) with the ground truth on
// ground_truth/pose. With ~mode eye_to_hand the camera stays and cmd_vel moves the tool marker (~model) beside
// a fixed target marker (~target_model at ~target_pose, its truth on ground_truth/target_pose). In lockstep mode it
// also publishes /clock and takes one step only when the answer to the last frame has come (a twist on cmd_vel stamped
// with that frame, the servo's state saying it will not send one, or an estimate that is not valid), or after
// ~lockstep_timeout_s of wall time, so a loop's result does not depend on the machine's load.
#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <std_srvs/Trigger.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <thread>

#include "servo_parameters.h"
#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/ServoState.h"
#include "stereo_ga_pose/core/data_paths.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/render/servo_simulator.h"
#include "stereo_ga_pose/ros/conversions.h"

namespace stereo_ga_pose
{
class SimStereoCameraNodelet : public nodelet::Nodelet
{
 public:
  ~SimStereoCameraNodelet() override
  {
    running_ = false;
    answered_.notify_all();
    if (thread_.joinable())
    {
      thread_.join();
    }
  }

 private:
  void onInit() override;
  /// ~start_pose, ~latency_s, ~hide_marker_after_s (re-read by ~reset) and ~rate (read at start).
  ServoSimulatorParams readParams(const ServoSimulatorParams& base) const;
  void run();
  void publishFrame(const ServoSimulator::Frame& f, const ros::Time& stamp);
  void cmdCallback(const geometry_msgs::TwistStampedConstPtr& msg);
  void stateCallback(const ServoStateConstPtr& msg);
  void estimateCallback(const EstimateConstPtr& msg);
  bool resetCallback(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  ros::Time clockNow() const;

  ros::NodeHandle nh_, pnh_;
  ros::Publisher image_pub_[2], info_pub_[2], truth_pub_, target_truth_pub_, clock_pub_;
  ros::Subscriber cmd_sub_, state_sub_, estimate_sub_, target_estimate_sub_;
  ros::ServiceServer reset_srv_;
  std::string frame_id_[2];
  bool lockstep_ = false;
  double lockstep_timeout_s_ = 0.5, cmd_timeout_s_ = 0.5;

  std::mutex mutex_;  // everything below
  std::condition_variable answered_;
  std::unique_ptr<ServoSimulator> sim_;
  bool reset_requested_ = false;
  ServoSimulatorParams pending_;
  ros::Time clock_offset_{1.0};  // sim time at the simulator's t = 0 (never 0: that reads as "no clock")
  ros::Time frame_stamp_;        // the frame waiting for its answer
  bool answer_ = false;
  Eigen::Matrix<double, 6, 1> command_ = Eigen::Matrix<double, 6, 1>::Zero();
  ros::Time command_received_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

void SimStereoCameraNodelet::onInit()
{
  nh_ = getNodeHandle();
  pnh_ = getPrivateNodeHandle();
  ServoSimulatorParams p;
  std::string model_path;
  std::string target_path;
  try
  {
    p.eye_to_hand = readEyeToHandMode(pnh_);
    model_path = pnh_.param<std::string>(
        "model", packageDataFile(p.eye_to_hand ? "config/model_tool.yaml" : "config/model_4ball.yaml"));
    const ObjectModel model = ObjectModel::loadFile(model_path);
    p.start.t = p.eye_to_hand ? Eigen::Vector3d(-0.1, 0.0, 0.7) : Eigen::Vector3d(0.05, -0.03, 0.7);
    p.target.t = Eigen::Vector3d(0.1, 0.0, 0.7);
    p.render.noise_sigma = readNumberParam(pnh_, "noise_sigma", 1.5);
    p.render.jpeg_quality = static_cast<int>(readNumberParam(pnh_, "jpeg_quality", 0));
    p.render.supersample = static_cast<int>(readNumberParam(pnh_, "supersample", 1));  // 2: smoother rims, 4x slower
    if (p.render.supersample < 1 || p.render.supersample > 4 || p.render.jpeg_quality < 0 ||
        p.render.jpeg_quality > 100)
    {
      throw ConfigError(pnh_.resolveName("supersample") + " must be 1 to 4 and " + pnh_.resolveName("jpeg_quality") +
                        " 0 (none) to 100");
    }
    p.seed = static_cast<std::uint64_t>(readNumberParam(pnh_, "seed", 1));
    p = readParams(p);
    lockstep_ = pnh_.param("lockstep", false);
    lockstep_timeout_s_ = readNumberParam(pnh_, "lockstep_timeout_s", 0.5);
    cmd_timeout_s_ = readNumberParam(pnh_, "cmd_timeout_s", 0.5);
    if (!(lockstep_timeout_s_ > 0.0 && lockstep_timeout_s_ <= 60.0) ||
        !(cmd_timeout_s_ > 0.0 && cmd_timeout_s_ <= 60.0))
    {
      throw ConfigError(pnh_.resolveName("lockstep_timeout_s") + " and " + pnh_.resolveName("cmd_timeout_s") +
                        " must be in (0, 60] s");
    }
    if (p.eye_to_hand)
    {
      target_path = pnh_.param<std::string>("target_model", packageDataFile("config/model_4ball.yaml"));
      sim_ = std::make_unique<ServoSimulator>(model, ObjectModel::loadFile(target_path), p);
    }
    else
    {
      sim_ = std::make_unique<ServoSimulator>(model, p);
    }
  }
  catch (const std::exception& e)
  {
    NODELET_FATAL("simulator not started: %s", e.what());
    return;
  }
  frame_id_[0] = pnh_.param<std::string>("frame_id", "stereo_left_optical");
  frame_id_[1] = pnh_.param<std::string>("right_frame_id", "stereo_right_optical");
  const char* side[2] = {"left", "right"};
  for (int c = 0; c < 2; ++c)
  {
    image_pub_[c] = nh_.advertise<sensor_msgs::Image>(std::string(side[c]) + "/image_rect_color", 2);
    info_pub_[c] = nh_.advertise<sensor_msgs::CameraInfo>(std::string(side[c]) + "/camera_info", 2);
  }
  truth_pub_ = nh_.advertise<geometry_msgs::PoseStamped>("ground_truth/pose", 10);
  if (p.eye_to_hand)
  {
    target_truth_pub_ = nh_.advertise<geometry_msgs::PoseStamped>("ground_truth/target_pose", 10);
    target_estimate_sub_ = nh_.subscribe("target_estimate", 10, &SimStereoCameraNodelet::estimateCallback, this);
  }
  if (lockstep_)
  {
    bool sim_time = false;
    nh_.param("/use_sim_time", sim_time, false);
    if (!sim_time)
    {
      NODELET_WARN("~lockstep publishes /clock, but /use_sim_time is not true: the other nodes keep the wall clock");
    }
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
  }
  cmd_sub_ = nh_.subscribe("cmd_vel", 10, &SimStereoCameraNodelet::cmdCallback, this);
  state_sub_ = nh_.subscribe("servo_state", 10, &SimStereoCameraNodelet::stateCallback, this);
  estimate_sub_ = nh_.subscribe("estimate", 10, &SimStereoCameraNodelet::estimateCallback, this);
  reset_srv_ = pnh_.advertiseService("reset", &SimStereoCameraNodelet::resetCallback, this);
  NODELET_INFO("simulated stereo camera: %s at %.1f Hz%s, %s from %s at [%.3f %.3f %.3f] m%s, latency %.3f s",
               nh_.resolveName("left/image_rect_color").c_str(), p.rate_hz, lockstep_ ? " (lockstep, /clock)" : "",
               p.eye_to_hand ? "eye-to-hand: the moving tool marker" : "marker", model_path.c_str(), p.start.t.x(),
               p.start.t.y(), p.start.t.z(), p.eye_to_hand ? (", the fixed target from " + target_path).c_str() : "",
               p.latency_s);
  running_ = true;
  thread_ = std::thread(&SimStereoCameraNodelet::run, this);
}

ServoSimulatorParams SimStereoCameraNodelet::readParams(const ServoSimulatorParams& base) const
{
  ServoSimulatorParams p = base;
  p.start = readPoseParam(pnh_, "start_pose", base.start);
  p.target = readPoseParam(pnh_, "target_pose", base.target);
  p.rate_hz = readNumberParam(pnh_, "rate", base.rate_hz);
  p.latency_s = readNumberParam(pnh_, "latency_s", base.latency_s);
  p.hide_marker_after_s = readNumberParam(pnh_, "hide_marker_after_s", base.hide_marker_after_s);
  p.validate();
  return p;
}

ros::Time SimStereoCameraNodelet::clockNow() const { return clock_offset_ + ros::Duration(sim_->time()); }

void SimStereoCameraNodelet::run()
{
  ros::WallRate rate(sim_->params().rate_hz);
  while (running_ && ros::ok())
  {
    ServoSimulator::Frame frame;
    ros::Time stamp;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (reset_requested_)
      {
        clock_offset_ = clockNow() + ros::Duration(sim_->dt());  // sim time never goes back
        sim_->reset(pending_);
        reset_requested_ = false;
        command_.setZero();
      }
      if (lockstep_)
      {
        rosgraph_msgs::Clock c;
        c.clock = clockNow();
        clock_pub_.publish(c);
      }
      frame = sim_->frame();
      stamp = lockstep_ ? clock_offset_ + ros::Duration(frame.stamp_s) : ros::Time::now();
      frame_stamp_ = stamp;
      answer_ = false;
    }
    publishFrame(frame, stamp);
    std::unique_lock<std::mutex> lock(mutex_);
    if (lockstep_)
    {
      answered_.wait_for(lock, std::chrono::duration<double>(lockstep_timeout_s_),
                         [this] { return answer_ || !running_ || reset_requested_; });
    }
    else
    {
      lock.unlock();
      rate.sleep();
      lock.lock();
    }
    const ros::Time now = lockstep_ ? clockNow() : ros::Time::now();
    const bool fresh = !command_received_.isZero() && (now - command_received_).toSec() <= cmd_timeout_s_ &&
                       (now - command_received_).toSec() >= -cmd_timeout_s_;
    sim_->step(fresh ? command_ : Eigen::Matrix<double, 6, 1>::Zero());
  }
}

void SimStereoCameraNodelet::publishFrame(const ServoSimulator::Frame& f, const ros::Time& stamp)
{
  const cv::Mat* img[2] = {&f.left, &f.right};
  const CameraCalibration* cal[2] = {&sim_->renderer().left(), &sim_->renderer().right()};
  geometry_msgs::PoseStamped truth;
  truth.header.stamp = stamp;
  truth.header.frame_id = frame_id_[0];
  truth.pose = ros_conversions::toPoseMsg(f.truth);
  truth_pub_.publish(truth);
  if (sim_->params().eye_to_hand)
  {
    truth.pose = ros_conversions::toPoseMsg(f.target);
    target_truth_pub_.publish(truth);
  }
  for (int c = 0; c < 2; ++c)
  {
    std_msgs::Header h;
    h.stamp = stamp;
    h.frame_id = frame_id_[c];
    sensor_msgs::CameraInfo info = ros_conversions::toCameraInfo(*cal[c]);
    info.header = h;
    info_pub_[c].publish(info);
    image_pub_[c].publish(cv_bridge::CvImage(h, sensor_msgs::image_encodings::BGR8, *img[c]).toImageMsg());
  }
}

void SimStereoCameraNodelet::cmdCallback(const geometry_msgs::TwistStampedConstPtr& msg)
{
  if (!msg->header.frame_id.empty() && msg->header.frame_id != frame_id_[0])
  {
    NODELET_ERROR_THROTTLE(1.0, "%s: the twist is in '%.64s'; this simulator takes the %s velocity in '%s'",
                           cmd_sub_.getTopic().c_str(), msg->header.frame_id.c_str(),
                           sim_->params().eye_to_hand ? "tool's" : "camera's", frame_id_[0].c_str());
    return;
  }
  Eigen::Matrix<double, 6, 1> v;
  v << msg->twist.linear.x, msg->twist.linear.y, msg->twist.linear.z, msg->twist.angular.x, msg->twist.angular.y,
      msg->twist.angular.z;
  if (!v.allFinite())
  {
    NODELET_ERROR_THROTTLE(1.0, "%s: a twist that is not finite: ignored", cmd_sub_.getTopic().c_str());
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  command_ = v;
  command_received_ = lockstep_ ? clockNow() : ros::Time::now();
  if (msg->header.stamp >= frame_stamp_)
  {
    answer_ = true;
    answered_.notify_all();
  }
}

void SimStereoCameraNodelet::stateCallback(const ServoStateConstPtr& msg)
{
  // The servo will send nothing for this frame.
  if (msg->state == ServoState::DISABLED || msg->state == ServoState::LOST)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (msg->header.stamp >= frame_stamp_)
    {
      answer_ = true;
      answered_.notify_all();
    }
  }
}

void SimStereoCameraNodelet::estimateCallback(const EstimateConstPtr& msg)
{
  // No pose for this frame: no twist will come from it.
  if (!msg->valid)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (msg->header.stamp >= frame_stamp_)
    {
      answer_ = true;
      answered_.notify_all();
    }
  }
}

bool SimStereoCameraNodelet::resetCallback(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  std::lock_guard<std::mutex> lock(mutex_);
  try
  {
    pending_ = readParams(sim_->params());
    pending_.rate_hz = sim_->params().rate_hz;  // the step rate is fixed at start
  }
  catch (const ConfigError& e)
  {
    res.success = false;
    res.message = e.what();
    return true;
  }
  reset_requested_ = true;
  answered_.notify_all();
  res.success = true;
  res.message = "the marker goes back to ~start_pose on the next step";
  return true;
}

}  // namespace stereo_ga_pose

PLUGINLIB_EXPORT_CLASS(stereo_ga_pose::SimStereoCameraNodelet, nodelet::Nodelet)
