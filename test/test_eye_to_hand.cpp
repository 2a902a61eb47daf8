// Several models in one node and eye-to-hand servoing through ROS (eye_to_hand.test: a fixed simulated camera,
// the tool marker moved by the command beside a fixed target). One estimator with ~models gives each marker its
// own ~<frame_id>/pose, pose_with_covariance, estimate and tf, a diagnostics line each, both in ~markers and one
// debug image, and no single-model ~pose; each pose matches its ground truth. Enabled, the eye_to_hand servo brings
// the tool from 150 mm and 25 degrees off its goal to it (the target's pose in the tool's frame at
// ~desired_relative_pose) within 10 s of simulated time and rests there; without ~desired_relative_pose it stays
// disabled.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "ros_service_util.h"
#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/ServoState.h"

namespace
{
struct Stamped
{
  double t;
  Eigen::Isometry3d T;
};

Eigen::Isometry3d toIso(const geometry_msgs::Pose& p)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(p.position.x, p.position.y, p.position.z));
  T.rotate(Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z).normalized());
  return T;
}

Eigen::Isometry3d iso(const Eigen::Vector3d& t, const Eigen::Quaterniond& q)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(t);
  T.rotate(q);
  return T;
}

double angleBetween(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return Eigen::Quaterniond(a.rotation()).angularDistance(Eigen::Quaterniond(b.rotation()));
}

// launch/servo_eye_to_hand_sim.launch's defaults: the target 0.7 m ahead, the goal the tool 0.2 m to its left.
const Eigen::Isometry3d kTarget = iso(Eigen::Vector3d(0.1, 0.0, 0.7), Eigen::Quaterniond::Identity());
const Eigen::Isometry3d kDesiredRelative = iso(Eigen::Vector3d(0.2, 0.0, 0.0), Eigen::Quaterniond::Identity());
const Eigen::Isometry3d kToolGoal = kTarget * kDesiredRelative.inverse();
constexpr double kTolT = 0.001, kTolR = 0.2 * M_PI / 180.0;

class Rig
{
 public:
  Rig() : tf_listener_(tf_buffer_)
  {
    subs_.push_back(nh_.subscribe("/ground_truth/tool_pose", 200, &Rig::onToolTruth, this));
    subs_.push_back(nh_.subscribe("/ground_truth/target_pose", 200, &Rig::onTargetTruth, this));
    subs_.push_back(nh_.subscribe("/stereo_ga_pose/tool_marker/pose", 200, &Rig::onToolPose, this));
    subs_.push_back(nh_.subscribe("/stereo_ga_pose/marker/pose", 200, &Rig::onTargetPose, this));
    subs_.push_back(nh_.subscribe("/stereo_ga_pose/markers", 20, &Rig::onMarkers, this));
    subs_.push_back(nh_.subscribe("/diagnostics", 50, &Rig::onDiagnostics, this));
    subs_.push_back(nh_.subscribe("/stereo_ga_pose/debug_image", 2, &Rig::onDebug, this));
    subs_.push_back(nh_.subscribe("/pbvs_servo/cmd_vel", 500, &Rig::onCmd, this));
    subs_.push_back(nh_.subscribe("/pbvs_servo/state", 100, &Rig::onState, this));
    spinner_.start();
  }

  template <class Done>
  bool waitWall(double seconds, Done done)
  {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(seconds);
    while (ros::ok() && ros::WallTime::now() < deadline)
    {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (done())
        {
          return true;
        }
      }
      ros::WallDuration(0.01).sleep();
    }
    return false;
  }

  bool enable(const std::string& service, bool on, std::string* message = nullptr)
  {
    return stereo_ga_pose::rostest_util::callSetBool(service, on, message);
  }

  std::mutex mutex_;
  std::map<double, Eigen::Isometry3d> tool_truth_, target_truth_;
  std::deque<Stamped> tool_poses_, target_poses_;
  std::set<std::string> marker_ns_;
  std::map<std::string, int> diag_levels_;  // status name -> its latest level
  int debug_width_ = 0;
  std::deque<geometry_msgs::TwistStamped> cmds_;
  stereo_ga_pose::ServoState state_;
  tf2_ros::Buffer tf_buffer_;

 private:
  void onToolTruth(const geometry_msgs::PoseStampedConstPtr& m) { add(&tool_truth_, m); }
  void onTargetTruth(const geometry_msgs::PoseStampedConstPtr& m) { add(&target_truth_, m); }
  void add(std::map<double, Eigen::Isometry3d>* to, const geometry_msgs::PoseStampedConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    (*to)[m->header.stamp.toSec()] = toIso(m->pose);
    while (to->size() > 2000)
    {
      to->erase(to->begin());
    }
  }
  void onToolPose(const geometry_msgs::PoseStampedConstPtr& m) { addPose(&tool_poses_, m); }
  void onTargetPose(const geometry_msgs::PoseStampedConstPtr& m) { addPose(&target_poses_, m); }
  void addPose(std::deque<Stamped>* to, const geometry_msgs::PoseStampedConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    EXPECT_EQ(m->header.frame_id, "stereo_left_optical");
    to->push_back({m->header.stamp.toSec(), toIso(m->pose)});
    while (to->size() > 2000)
    {
      to->pop_front();
    }
  }
  void onMarkers(const visualization_msgs::MarkerArrayConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& k : m->markers)
    {
      marker_ns_.insert(k.ns);
    }
  }
  void onDiagnostics(const diagnostic_msgs::DiagnosticArrayConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& s : m->status)
    {
      diag_levels_[s.name] = s.level;
    }
  }
  void onDebug(const sensor_msgs::ImageConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    debug_width_ = static_cast<int>(m->width);
  }
  void onCmd(const geometry_msgs::TwistStampedConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    cmds_.push_back(*m);
  }
  void onState(const stereo_ga_pose::ServoStateConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = *m;
  }

  ros::NodeHandle nh_;
  std::vector<ros::Subscriber> subs_;
  tf2_ros::TransformListener tf_listener_;
  ros::AsyncSpinner spinner_{2};
};

Rig* rig = nullptr;

bool advertised(const std::string& topic)
{
  ros::master::V_TopicInfo topics;
  ros::master::getTopics(topics);
  for (const auto& t : topics)
  {
    if (t.name == topic)
    {
      return true;
    }
  }
  return false;
}
}  // namespace

TEST(EyeToHand, OneNodeGivesEachModelItsOwnPoseTopicsTfAndDiagnostics)
{
  // Both markers found many times, each pose matching its own ground truth.
  ASSERT_TRUE(rig->waitWall(120.0, [] { return rig->tool_poses_.size() >= 20 && rig->target_poses_.size() >= 20; }))
      << "poses: tool " << rig->tool_poses_.size() << ", target " << rig->target_poses_.size();
  {
    std::lock_guard<std::mutex> lock(rig->mutex_);
    int compared = 0;
    const auto compare =
        [&](const std::deque<Stamped>& poses, const std::map<double, Eigen::Isometry3d>& truth, const char* what)
    {
      for (const Stamped& p : poses)
      {
        const auto it = truth.find(p.t);
        if (it == truth.end())
        {
          continue;
        }
        EXPECT_LT((p.T.translation() - it->second.translation()).norm(), 0.003) << what << " at " << p.t;
        EXPECT_LT(angleBetween(p.T, it->second), 1.0 * M_PI / 180.0) << what << " at " << p.t;
        ++compared;
      }
    };
    compare(rig->tool_poses_, rig->tool_truth_, "tool_marker");
    compare(rig->target_poses_, rig->target_truth_, "marker");
    EXPECT_GE(compared, 30);
  }
  // Each model's topics under ~<frame_id>/; no single-model ~pose.
  for (const char* t : {"/stereo_ga_pose/tool_marker/pose_with_covariance", "/stereo_ga_pose/tool_marker/estimate",
                        "/stereo_ga_pose/marker/pose_with_covariance", "/stereo_ga_pose/marker/estimate"})
  {
    EXPECT_TRUE(advertised(t)) << t;
  }
  EXPECT_FALSE(advertised("/stereo_ga_pose/pose"));
  const auto estimate =
      ros::topic::waitForMessage<stereo_ga_pose::Estimate>("/stereo_ga_pose/tool_marker/estimate", ros::Duration(30.0));
  ASSERT_TRUE(estimate);
  EXPECT_TRUE(estimate->valid);
  // Each model's colour services under its namespace.
  EXPECT_TRUE(ros::service::waitForService("/stereo_ga_pose/tool_marker/save_colors", ros::Duration(5.0)));
  EXPECT_TRUE(ros::service::waitForService("/stereo_ga_pose/marker/calibrate_colors", ros::Duration(5.0)));
  // tf: each model's frame_id is its own child frame.
  for (const char* child : {"tool_marker", "marker"})
  {
    std::string why;
    EXPECT_TRUE(rig->tf_buffer_.canTransform("stereo_left_optical", child, ros::Time(0), ros::Duration(10.0), &why))
        << child << ": " << why;
  }
  // Markers and the debug image show every model; diagnostics a line per model.
  EXPECT_TRUE(rig->waitWall(30.0,
                            []
                            {
                              return rig->marker_ns_.count("tool_marker") && rig->marker_ns_.count("marker") &&
                                     rig->debug_width_ > 0 &&
                                     rig->diag_levels_.count("stereo_ga_pose: pose estimation: tool_marker") &&
                                     rig->diag_levels_.count("stereo_ga_pose: pose estimation: marker");
                            }));
  std::lock_guard<std::mutex> lock(rig->mutex_);
  EXPECT_EQ(rig->debug_width_, 1280);  // both cameras side by side
  EXPECT_EQ(rig->diag_levels_["stereo_ga_pose: pose estimation: tool_marker"], 0);
  EXPECT_EQ(rig->diag_levels_["stereo_ga_pose: pose estimation: marker"], 0);
  EXPECT_EQ(rig->diag_levels_["stereo_ga_pose: pose estimation"], 0);
}

TEST(EyeToHand, WithoutItsGoalTheServoStaysDisabled)
{
  std::string message;
  EXPECT_FALSE(rig->enable("/pbvs_servo_no_goal/enable", true, &message));
  EXPECT_NE(message.find("desired_relative_pose"), std::string::npos) << message;
}

TEST(EyeToHand, ConvergesFrom150mmAnd25Degrees)
{
  // The launch's start: the tool 150 mm and 25 degrees off its goal.
  const Eigen::Isometry3d start =
      iso(Eigen::Vector3d(-0.192, 0.065, 0.8), Eigen::Quaterniond(0.97630, 0.09446, 0.18892, 0.04723).normalized());
  EXPECT_NEAR((start.translation() - kToolGoal.translation()).norm(), 0.15, 0.002);
  EXPECT_NEAR(angleBetween(start, kToolGoal) * 180.0 / M_PI, 25.0, 0.1);
  // The tool is still where it started (the servo is disabled), and the servo sees both markers.
  ASSERT_TRUE(rig->waitWall(60.0, [] { return rig->state_.pose_fresh && !rig->tool_truth_.empty(); }))
      << "the servo never had a fresh pair of poses";
  {
    std::lock_guard<std::mutex> lock(rig->mutex_);
    EXPECT_LT((rig->tool_truth_.rbegin()->second.translation() - start.translation()).norm(), 1e-6);
    EXPECT_EQ(rig->state_.state, "disabled");
    EXPECT_TRUE(rig->cmds_.empty()) << "a disabled servo sent a twist";
  }
  ASSERT_TRUE(rig->enable("/pbvs_servo/enable", true));
  const double t0 = ros::Time::now().toSec();
  double converged_at = -1.0;
  bool stayed = true;
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(240.0);
  while (ros::ok() && ros::WallTime::now() < deadline && ros::Time::now().toSec() < t0 + 10.0)
  {
    {
      std::lock_guard<std::mutex> lock(rig->mutex_);
      for (auto it = rig->tool_truth_.lower_bound(t0); it != rig->tool_truth_.end(); ++it)
      {
        const bool in = (it->second.translation() - kToolGoal.translation()).norm() <= kTolT &&
                        angleBetween(it->second, kToolGoal) <= kTolR;
        if (in && converged_at < 0.0)
        {
          converged_at = it->first;
        }
        if (converged_at >= 0.0 && it->first > converged_at && !in)
        {
          stayed = false;
        }
      }
    }
    ros::WallDuration(0.01).sleep();
  }
  EXPECT_LT(ros::WallTime::now(), deadline) << "the simulated clock stalled";
  EXPECT_TRUE(rig->enable("/pbvs_servo/enable", false));
  std::lock_guard<std::mutex> lock(rig->mutex_);
  const Eigen::Isometry3d& last = rig->tool_truth_.rbegin()->second;
  const double t_err = (last.translation() - kToolGoal.translation()).norm(), r_err = angleBetween(last, kToolGoal);
  // The target never moved; the relative pose reached its goal.
  EXPECT_LT((rig->target_truth_.rbegin()->second.translation() - kTarget.translation()).norm(), 1e-9);
  const Eigen::Isometry3d relative = last.inverse() * rig->target_truth_.rbegin()->second;
  std::cout << "eye_to_hand: converged after " << (converged_at >= 0.0 ? converged_at - t0 : -1.0) << " s, final "
            << t_err * 1000 << " mm " << r_err * 180 / M_PI << " deg; the target in the tool's frame ["
            << relative.translation().transpose() << "]" << std::endl;
  EXPECT_GE(converged_at, 0.0) << "the tool never came within 1 mm and 0.2 deg of its goal";
  EXPECT_LE(converged_at - t0, 10.0);
  EXPECT_TRUE(stayed) << "the tool left the tolerance after converging";
  EXPECT_LE(t_err, kTolT);
  EXPECT_LE(r_err, kTolR);
  EXPECT_LT((relative.translation() - kDesiredRelative.translation()).norm(), kTolT);
  ASSERT_FALSE(rig->cmds_.empty());
  for (const auto& c : rig->cmds_)
  {
    EXPECT_EQ(c.header.frame_id, "stereo_left_optical");  // the tool's twist in the camera frame
    EXPECT_TRUE(std::isfinite(c.twist.linear.x) && std::isfinite(c.twist.angular.z));
  }
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_eye_to_hand");
  Rig r;
  rig = &r;
  return RUN_ALL_TESTS();
}
