// The closed loop through ROS (servo_loop.test: launch/servo_sim.launch in lockstep): the simulated camera,
// the estimator and the PBVS servo. From several starts, one 150 mm and 25 degrees off, the true pose
// (/ground_truth/pose) reaches the goal within 10 s of simulated time without overshoot, and the twist then
// rests; with 0.1 s of image latency it still converges; when the marker is hidden the servo stops with one
// zero twist within ~pose_timeout_s and says `lost`; a disabled servo sends nothing; bad parameters and a
// refused reconfigure leave it disabled.
#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include <Eigen/Geometry>
#include <cmath>
#include <deque>
#include <mutex>
#include <sstream>

#include "ros_service_util.h"
#include "stereo_ga_pose/ServoState.h"

namespace
{
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct Truth
{
  double t;
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};
struct Command
{
  double stamp, received;
  Vec6 v;
};

Eigen::Quaterniond quat(double deg, Eigen::Vector3d axis)
{
  return Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()));
}

Eigen::Vector3d rotationVector(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b)
{
  Eigen::AngleAxisd aa(a * b.conjugate());
  double angle = aa.angle();
  if (angle > M_PI)
  {
    angle -= 2 * M_PI;
  }
  return aa.axis() * angle;
}

const Eigen::Vector3d kGoalT(0.0, 0.0, 0.6);  // launch/servo_sim.launch's default desired_pose
const Eigen::Quaterniond kGoalQ = Eigen::Quaterniond::Identity();
constexpr double kTolT = 0.001, kTolR = 0.2 * M_PI / 180.0;

class Loop
{
 public:
  Loop()
  {
    truth_sub_ = nh_.subscribe("/ground_truth/pose", 100, &Loop::onTruth, this);
    cmd_sub_ = nh_.subscribe("/pbvs_servo/cmd_vel", 100, &Loop::onCmd, this);
    state_sub_ = nh_.subscribe("/pbvs_servo/state", 100, &Loop::onState, this);
    base_sub_ = nh_.subscribe("/pbvs_servo_base/cmd_vel", 100, &Loop::onBaseCmd, this);
    // The camera looks along base_link's x, 0.3 m ahead and 0.5 m up (the usual optical rotation).
    geometry_msgs::TransformStamped T;
    T.header.stamp = ros::Time(0);
    T.header.frame_id = "base_link";
    T.child_frame_id = "stereo_left_optical";
    T.transform.translation.x = 0.3;
    T.transform.translation.z = 0.5;
    T.transform.rotation.x = -0.5;
    T.transform.rotation.y = 0.5;
    T.transform.rotation.z = -0.5;
    T.transform.rotation.w = 0.5;
    static_tf_.sendTransform(T);
    spinner_.start();
  }

  bool enable(bool on, const std::string& service = "/pbvs_servo/enable", std::string* message = nullptr)
  {
    return stereo_ga_pose::rostest_util::callSetBool(service, on, message);
  }

  /// Puts the marker back at `start` and waits until the estimator has it (the servo's pose is fresh).
  double reset(const Eigen::Vector3d& t, const Eigen::Quaterniond& q, double latency_s, double hide_after_s)
  {
    std::ostringstream pose;
    pose.precision(10);
    pose << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " " << q.y() << " " << q.z() << " " << q.w();
    ros::param::set("/stereo/sim_stereo_camera/start_pose", pose.str());
    ros::param::set("/stereo/sim_stereo_camera/latency_s", latency_s);
    ros::param::set("/stereo/sim_stereo_camera/hide_marker_after_s", hide_after_s);
    std_srvs::Trigger trig;
    EXPECT_TRUE(ros::service::waitForService("/stereo/sim_stereo_camera/reset", ros::Duration(30.0)));
    EXPECT_TRUE(ros::service::call("/stereo/sim_stereo_camera/reset", trig) && trig.response.success)
        << trig.response.message;
    // The first frame at the start pose is t = 0 of the simulator's clock after the reset.
    double t_reset = -1.0;
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(60.0);
    while (ros::ok() && ros::WallTime::now() < deadline)
    {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (t_reset < 0.0)
        {
          for (const Truth& s : truths_)
          {
            if ((s.p - t).norm() < 1e-9 && s.q.angularDistance(q) < 1e-9)
            {
              t_reset = s.t;
              break;
            }
          }
        }
        else if (state_.pose_fresh && state_.header.stamp.toSec() > t_reset + latency_s)
        {
          break;
        }
      }
      ros::WallDuration(0.005).sleep();
    }
    EXPECT_GE(t_reset, 0.0) << "the simulator never showed the start pose";
    std::lock_guard<std::mutex> lock(mutex_);
    EXPECT_TRUE(state_.pose_fresh) << "the estimator never found the marker at the start pose";
    return t_reset - latency_s;
  }

  void clear()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    truths_.clear();
    cmds_.clear();
    states_.clear();
  }

  /// Waits (simulated time) until `until`, or until `done` holds; wall-time guard of 240 s.
  template <class Done>
  void runUntil(double until, Done done)
  {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(240.0);
    while (ros::ok() && ros::WallTime::now() < deadline && ros::Time::now().toSec() < until)
    {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (done())
        {
          return;
        }
      }
      ros::WallDuration(0.005).sleep();
    }
    EXPECT_LT(ros::WallTime::now(), deadline) << "the simulated clock stalled";
  }

  std::mutex mutex_;
  std::deque<Truth> truths_;
  std::deque<Command> cmds_;
  std::deque<stereo_ga_pose::ServoState> states_;
  std::deque<geometry_msgs::TwistStamped> base_cmds_;  // the output_frame servo's
  stereo_ga_pose::ServoState state_;

 private:
  void onTruth(const geometry_msgs::PoseStampedConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto& o = m->pose.orientation;
    truths_.push_back({m->header.stamp.toSec(),
                       Eigen::Vector3d(m->pose.position.x, m->pose.position.y, m->pose.position.z),
                       Eigen::Quaterniond(o.w, o.x, o.y, o.z)});
  }
  void onCmd(const geometry_msgs::TwistStampedConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Vec6 v;
    v << m->twist.linear.x, m->twist.linear.y, m->twist.linear.z, m->twist.angular.x, m->twist.angular.y,
        m->twist.angular.z;
    EXPECT_TRUE(v.allFinite());
    EXPECT_EQ(m->header.frame_id, "stereo_left_optical");
    cmds_.push_back({m->header.stamp.toSec(), ros::Time::now().toSec(), v});
  }
  void onBaseCmd(const geometry_msgs::TwistStampedConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    base_cmds_.push_back(*m);
  }
  void onState(const stereo_ga_pose::ServoStateConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = *m;
    states_.push_back(*m);
  }

  ros::NodeHandle nh_;
  ros::Subscriber truth_sub_, cmd_sub_, state_sub_, base_sub_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  ros::AsyncSpinner spinner_{2};
};

Loop* loop = nullptr;

struct Result
{
  double converged_after = -1.0;  // s after enabling; < 0: never
  double t_err = 0.0, r_err = 0.0;
  double t_overshoot = 0.0, r_overshoot = 0.0;
  double mean_v_last_s = 0.0, mean_w_last_s = 0.0;
  bool stayed = true;
};

/// Enables the servo from `start` and follows the true pose for 10 s of simulated time.
Result converge(const Eigen::Vector3d& t, const Eigen::Quaterniond& q, double latency_s)
{
  EXPECT_TRUE(loop->enable(false));
  loop->reset(t, q, latency_s, -1.0);
  loop->clear();
  EXPECT_TRUE(loop->enable(true));
  const double t0 = ros::Time::now().toSec();
  double converged_at = -1.0;
  loop->runUntil(t0 + 10.0 + latency_s,
                 [&]
                 {
                   if (converged_at < 0.0 && !loop->truths_.empty())
                   {
                     const Truth& s = loop->truths_.back();
                     if ((s.p - kGoalT).norm() <= kTolT && s.q.angularDistance(kGoalQ) <= kTolR)
                     {
                       converged_at = s.t;
                     }
                   }
                   return false;  // the whole 10 s: the last second is the steady state
                 });
  EXPECT_TRUE(loop->enable(false));

  std::lock_guard<std::mutex> lock(loop->mutex_);
  Result r;
  const Eigen::Vector3d e_t0 = t - kGoalT;
  const Eigen::Vector3d e_r0 = rotationVector(q, kGoalQ);
  double t_end = 0.0;
  for (const Truth& s : loop->truths_)
  {
    r.t_overshoot = std::max(r.t_overshoot, -(s.p - kGoalT).dot(e_t0) / e_t0.squaredNorm());
    r.r_overshoot = std::max(r.r_overshoot, -rotationVector(s.q, kGoalQ).dot(e_r0) / e_r0.squaredNorm());
    r.t_err = (s.p - kGoalT).norm();
    r.r_err = s.q.angularDistance(kGoalQ);
    if (converged_at >= 0.0 && s.t >= converged_at && (r.t_err > kTolT || r.r_err > kTolR))
    {
      r.stayed = false;
    }
    t_end = std::max(t_end, s.t);
  }
  if (converged_at >= 0.0)
  {
    r.converged_after = converged_at - t0;
  }
  int n = 0;
  for (const Command& c : loop->cmds_)
  {
    if (c.stamp >= t_end - 1.0 && c.stamp <= t_end)
    {
      r.mean_v_last_s += c.v.head<3>().norm();
      r.mean_w_last_s += c.v.tail<3>().norm();
      ++n;
    }
  }
  EXPECT_GT(n, 15) << "fewer twists than frames in the last second";
  r.mean_v_last_s /= std::max(n, 1);
  r.mean_w_last_s /= std::max(n, 1);
  std::cout << "servo_loop: start [" << t.transpose() << "] " << q.angularDistance(kGoalQ) * 180 / M_PI
            << " deg, latency " << latency_s << " s: converged after " << r.converged_after << " s, final "
            << r.t_err * 1000 << " mm " << r.r_err * 180 / M_PI << " deg, overshoot " << r.t_overshoot << " / "
            << r.r_overshoot << ", last second |v| " << r.mean_v_last_s * 1000 << " mm/s |w| "
            << r.mean_w_last_s * 180 / M_PI << " deg/s" << std::endl;
  return r;
}

// The output_frame servo saw the same poses: its twist is the camera-frame twist rotated into base_link
// (base_link x = the optical z, y = -x, z = -y).
void expectSameTwistInBaseLink()
{
  std::lock_guard<std::mutex> lock(loop->mutex_);
  int matched = 0;
  for (const geometry_msgs::TwistStamped& b : loop->base_cmds_)
  {
    EXPECT_EQ(b.header.frame_id, "base_link");
    for (const Command& c : loop->cmds_)
    {
      if (std::abs(c.stamp - b.header.stamp.toSec()) < 1e-9 && c.v.head<3>().norm() > 1e-3)
      {
        EXPECT_NEAR(b.twist.linear.x, c.v[2], 1e-6);
        EXPECT_NEAR(b.twist.linear.y, -c.v[0], 1e-6);
        EXPECT_NEAR(b.twist.linear.z, -c.v[1], 1e-6);
        EXPECT_NEAR(b.twist.angular.x, c.v[5], 1e-6);
        EXPECT_NEAR(b.twist.angular.y, -c.v[3], 1e-6);
        EXPECT_NEAR(b.twist.angular.z, -c.v[4], 1e-6);
        ++matched;
      }
    }
  }
  EXPECT_GT(matched, 20) << "twists of the output_frame servo matched to the camera-frame servo's";
}

void expectConverged(const Result& r)
{
  EXPECT_GE(r.converged_after, 0.0) << "never within 1 mm and 0.2 deg of the goal";
  EXPECT_LE(r.converged_after, 10.0);
  EXPECT_TRUE(r.stayed) << "left the tolerance after converging";
  EXPECT_LE(r.t_err, kTolT);
  EXPECT_LE(r.r_err, kTolR);
  EXPECT_LE(r.t_overshoot, 0.2);
  EXPECT_LE(r.r_overshoot, 0.2);
  EXPECT_LE(r.mean_v_last_s, 0.001);
  EXPECT_LE(r.mean_w_last_s, 0.2 * M_PI / 180.0);
}
}  // namespace

TEST(ServoLoop, ConvergesFrom150mmAnd25Degrees)
{
  {
    std::lock_guard<std::mutex> lock(loop->mutex_);
    loop->base_cmds_.clear();
  }
  expectConverged(converge(Eigen::Vector3d(0.092, -0.065, 0.7), quat(25.0, Eigen::Vector3d(1, 2, 0.5)), 0.0));
  expectSameTwistInBaseLink();
}

TEST(ServoLoop, ConvergesFromOtherStarts)
{
  expectConverged(converge(Eigen::Vector3d(-0.06, 0.04, 0.55), quat(15.0, Eigen::Vector3d(0, 1, 0.3)), 0.0));
  expectConverged(converge(Eigen::Vector3d(0.03, 0.05, 0.72), quat(12.0, Eigen::Vector3d(1, -0.4, 0)), 0.0));
}

TEST(ServoLoop, ConvergesWithImageLatency)
{
  expectConverged(converge(Eigen::Vector3d(0.092, -0.065, 0.7), quat(25.0, Eigen::Vector3d(1, 2, 0.5)), 0.1));
}

TEST(ServoLoop, DisabledSendsNothing)
{
  ASSERT_TRUE(loop->enable(false));
  loop->reset(Eigen::Vector3d(0.05, 0.02, 0.65), quat(8.0, Eigen::Vector3d(0, 0, 1)), 0.0, -1.0);
  loop->clear();
  const double t0 = ros::Time::now().toSec();
  loop->runUntil(t0 + 1.0, [] { return false; });
  std::lock_guard<std::mutex> lock(loop->mutex_);
  EXPECT_TRUE(loop->cmds_.empty()) << loop->cmds_.size() << " twists from a disabled servo";
  EXPECT_EQ(loop->state_.state, "disabled");
  EXPECT_TRUE(loop->state_.pose_fresh);
  EXPECT_GT(loop->state_.translation_error, 0.03);  // the error is still reported
}

TEST(ServoLoop, AHiddenMarkerStopsItWithinThePoseTimeout)
{
  ASSERT_TRUE(loop->enable(false));
  const double hide_after = 1.5;
  const double t_reset =
      loop->reset(Eigen::Vector3d(0.06, -0.04, 0.7), quat(10.0, Eigen::Vector3d(1, 1, 0)), 0.0, hide_after);
  loop->clear();
  ASSERT_TRUE(loop->enable(true));
  const double t_hide = t_reset + hide_after;
  const double timeout = 0.2;  // config/servo.yaml's pose_timeout_s
  loop->runUntil(t_hide + 1.0, [] { return false; });
  std::lock_guard<std::mutex> lock(loop->mutex_);
  ASSERT_FALSE(loop->cmds_.empty());
  // Moving before the board came, then exactly one zero twist, sent within the timeout (plus a frame).
  int moving_before = 0, zeros_after = 0, moving_after = 0;
  double first_zero = -1.0;
  for (const Command& c : loop->cmds_)
  {
    if (c.received < t_hide)
    {
      moving_before += !c.v.isZero(0.0);
      continue;
    }
    if (c.v.isZero(0.0))
    {
      ++zeros_after;
      first_zero = first_zero < 0.0 ? c.received : first_zero;
    }
    else
    {
      ++moving_after;
      EXPECT_LT(c.stamp, t_hide) << "a twist from a frame without the marker";
    }
  }
  EXPECT_GT(moving_before, 10);
  EXPECT_EQ(zeros_after, 1) << "one zero twist, then nothing";
  EXPECT_LE(moving_after, 1);  // the twist of the last visible frame may arrive after the board
  EXPECT_GE(first_zero, t_hide);
  EXPECT_LE(first_zero, t_hide + timeout + 2.0 / 30.0);
  EXPECT_EQ(loop->state_.state, "lost");
  EXPECT_FALSE(loop->state_.pose_fresh);
  EXPECT_TRUE(loop->state_.enabled);
  loop->enable(false);
}

TEST(ServoLoop, BadParametersLeaveItDisabled)
{
  std::string message;
  EXPECT_FALSE(loop->enable(true, "/pbvs_servo_bad/enable", &message));
  EXPECT_NE(message.find("desired_pose"), std::string::npos) << message;
}

TEST(ServoLoop, ARefusedReconfigureDisablesItAndAnswersTheValuesInForce)
{
  ASSERT_TRUE(loop->enable(true));
  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::DoubleParameter d;
  d.name = "gain_lambda_0";
  d.value = 0.1;  // below lambda_inf (0.5): refused
  srv.request.config.doubles.push_back(d);
  ASSERT_TRUE(ros::service::call("/pbvs_servo/set_parameters", srv));
  bool found = false;
  for (const auto& p : srv.response.config.doubles)
  {
    if (p.name == "gain_lambda_0")
    {
      found = true;
      EXPECT_DOUBLE_EQ(p.value, 1.5);  // config/servo.yaml's
    }
  }
  EXPECT_TRUE(found);
  ros::WallDuration(0.3).sleep();
  std::lock_guard<std::mutex> lock(loop->mutex_);
  EXPECT_FALSE(loop->state_.enabled);
  // An accepted one is taken.
  d.value = 3.0;
  srv.request.config.doubles = {d};
  ASSERT_TRUE(ros::service::call("/pbvs_servo/set_parameters", srv));
  for (const auto& p : srv.response.config.doubles)
  {
    if (p.name == "gain_lambda_0")
    {
      EXPECT_DOUBLE_EQ(p.value, 3.0);
    }
  }
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_servo_loop");
  Loop l;
  loop = &l;
  return RUN_ALL_TESTS();
}
