// The PBVS controller without ROS: the closed exponential-map loop converges from many starts without
// overshoot, the twist is saturated and always finite, a stale or bad pose stops it with one zero twist, bad
// parameters are refused by name; and the simulator's stepping moves the marker as vpSimulatorCamera would.
#include <gtest/gtest.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpQuaternionVector.h>
#include <visp3/robot/vpSimulatorCamera.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgproc.hpp>
#include <random>
#include <regex>
#include <sstream>

#include "stereo_ga_pose/control/pbvs_controller.h"
#include "stereo_ga_pose/core/data_paths.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/render/servo_simulator.h"

using namespace stereo_ga_pose;
using Twist = Eigen::Matrix<double, 6, 1>;

namespace
{
constexpr double kDt = 1.0 / 30.0;

ServoParams defaults()
{
  ServoParams p;
  p.desired = ServoParams::defaultDesired();
  return p;
}

Pose poseOf(double x, double y, double z, const Eigen::Vector3d& axis = Eigen::Vector3d::UnitX(), double deg = 0.0)
{
  Pose p;
  p.t = Eigen::Vector3d(x, y, z);
  p.q = Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()));
  return p;
}

/// The rotation from b to a as a rotation vector (theta * u).
Eigen::Vector3d rotationVector(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b)
{
  const Eigen::AngleAxisd aa(a * b.conjugate());
  Eigen::Vector3d v = aa.axis() * aa.angle();
  if (aa.angle() > M_PI)
  {
    v = aa.axis() * (aa.angle() - 2 * M_PI);
  }
  return v;
}

struct LoopResult
{
  bool converged = false;
  double seconds = 0.0;
  double t_err = 0.0, r_err = 0.0;
  double t_overshoot = 0.0, r_overshoot = 0.0;  // the farthest past the goal along the first error, / that error
  bool twist_finite = true, within_limits = true;
};

/// The loop of ViSP's tutorial-simu-pbvs: measure, command, move the camera for one step.
LoopResult runLoop(const ServoParams& params, const Pose& start, double max_s = 10.0)
{
  PbvsController c(params);
  c.setEnabled(true, 0.0);
  Pose cMo = start;
  const Eigen::Vector3d e_t0 = start.t - params.desired.t;
  const Eigen::Vector3d e_r0 = rotationVector(start.q, params.desired.q);
  LoopResult r;
  for (int k = 0; k * kDt <= max_s; ++k)
  {
    const double t = k * kDt;
    const ServoOutput out = c.update(cMo, t, t);
    EXPECT_TRUE(out.publish);
    r.twist_finite = r.twist_finite && out.twist.allFinite();
    r.within_limits = r.within_limits && out.twist.head<3>().norm() <= params.max_linear_mps + 1e-12 &&
                      out.twist.tail<3>().norm() <= params.max_angular_rps + 1e-12;
    if (e_t0.norm() > 1e-9)
    {
      r.t_overshoot = std::max(r.t_overshoot, -(cMo.t - params.desired.t).dot(e_t0) / e_t0.squaredNorm());
    }
    if (e_r0.norm() > 1e-9)
    {
      r.r_overshoot = std::max(r.r_overshoot, -rotationVector(cMo.q, params.desired.q).dot(e_r0) / e_r0.squaredNorm());
    }
    r.t_err = out.translation_error_m;
    r.r_err = out.rotation_error_rad;
    if (out.state == ServoStateWord::Converged && !r.converged)
    {
      r.converged = true;
      r.seconds = t;
    }
    cMo = applyCameraTwist(cMo, out.twist, kDt);
  }
  return r;
}
}  // namespace

TEST(Servo, ConvergesFromManyStartsWithoutOvershoot)
{
  ServoParams p;
  p.desired = ServoParams::defaultDesired();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int starts = 40;
  for (int i = 0; i < starts; ++i)
  {
    // Up to 150 mm off in every direction and up to 30 degrees about a random axis.
    Eigen::Vector3d dt(u(rng), u(rng), u(rng));
    dt = dt.normalized() * 0.15 * (0.2 + 0.8 * std::abs(u(rng)));
    const Eigen::Vector3d axis(u(rng), u(rng), u(rng));
    const Pose start = poseOf(dt.x(), dt.y(), 0.6 + dt.z(), axis, 30.0 * std::abs(u(rng)));
    const LoopResult r = runLoop(p, start);
    SCOPED_TRACE("start " + std::to_string(i));
    EXPECT_TRUE(r.converged);
    EXPECT_LE(r.seconds, 10.0);
    EXPECT_LT(r.t_err, 1e-4);
    EXPECT_LT(r.r_err, 1e-3);
    EXPECT_LE(r.t_overshoot, 0.2);
    EXPECT_LE(r.r_overshoot, 0.2);
    EXPECT_TRUE(r.twist_finite);
    EXPECT_TRUE(r.within_limits);
  }
}

TEST(Servo, FromTheHardStartWithinTenSecondsAtDefaultGains)
{
  ServoParams p;
  p.desired = ServoParams::defaultDesired();
  // 150 mm and 25 degrees off: the rostest's hardest start.
  const LoopResult r = runLoop(p, poseOf(0.09, -0.06, 0.6 + 0.1, Eigen::Vector3d(1, 2, 0.5), 25.0));
  std::cout << "converged in " << r.seconds << " s, overshoot " << r.t_overshoot << " / " << r.r_overshoot
            << " of the first error\n";
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.seconds, 10.0);
  EXPECT_LE(r.t_overshoot, 0.2);
  EXPECT_LE(r.r_overshoot, 0.2);
}

TEST(Servo, StartsDisabledAndSendsNothing)
{
  PbvsController c(defaults());
  EXPECT_FALSE(c.enabled());
  const ServoOutput out = c.update(poseOf(0.1, 0, 0.8), 1.0, 1.0);
  EXPECT_FALSE(out.publish);
  EXPECT_EQ(out.state, ServoStateWord::Disabled);
  EXPECT_NEAR(out.translation_error_m, std::hypot(0.1, 0.2), 1e-12);  // still measured, for ~state
  EXPECT_FALSE(c.tick(1.5).publish);
}

TEST(Servo, SaturatesTheWholeTwistKeepingItsDirection)
{
  ServoParams wide;
  wide.desired = ServoParams::defaultDesired();
  wide.max_linear_mps = 10.0;
  wide.max_angular_rps = 10.0;
  ServoParams tight = wide;
  tight.max_linear_mps = 0.02;
  tight.max_angular_rps = 0.05;
  const Pose far = poseOf(0.3, -0.2, 1.2, Eigen::Vector3d(0, 1, 1), 40.0);
  PbvsController a(wide), b(tight);
  a.setEnabled(true, 0.0);
  b.setEnabled(true, 0.0);
  const ServoOutput free = a.update(far, 0.0, 0.0);
  const ServoOutput sat = b.update(far, 0.0, 0.0);
  EXPECT_FALSE(free.saturated);
  EXPECT_TRUE(sat.saturated);
  EXPECT_LE(sat.twist.head<3>().norm(), tight.max_linear_mps + 1e-12);
  EXPECT_LE(sat.twist.tail<3>().norm(), tight.max_angular_rps + 1e-12);
  // One limit is reached exactly, and the twist points where the unsaturated law pointed.
  EXPECT_NEAR(
      std::max(sat.twist.head<3>().norm() / tight.max_linear_mps, sat.twist.tail<3>().norm() / tight.max_angular_rps),
      1.0, 1e-9);
  EXPECT_NEAR(sat.twist.normalized().dot(free.twist.normalized()), 1.0, 1e-9);
}

TEST(Servo, AStalePoseStopsItWithOneZeroTwist)
{
  ServoParams p;
  p.desired = ServoParams::defaultDesired();
  PbvsController c(p);
  c.setEnabled(true, 0.0);
  ASSERT_TRUE(c.update(poseOf(0.05, 0, 0.7), 1.0, 1.0).publish);
  EXPECT_FALSE(c.tick(1.1).publish);  // within pose_timeout_s: the twist already sent stands
  EXPECT_EQ(c.tick(1.1).state, ServoStateWord::Servoing);
  const ServoOutput stop = c.tick(1.0 + p.pose_timeout_s + 0.01);
  EXPECT_TRUE(stop.publish);
  EXPECT_TRUE(stop.twist.isZero(0.0));
  EXPECT_EQ(stop.state, ServoStateWord::Lost);
  EXPECT_FALSE(c.tick(1.5).publish);  // then nothing
  EXPECT_FALSE(c.tick(2.0).publish);
  // A pose that arrives late is not used either.
  const ServoOutput late = c.update(poseOf(0.05, 0, 0.7), 2.0, 2.0 + p.pose_timeout_s + 0.05);
  EXPECT_FALSE(late.publish);
  EXPECT_EQ(late.state, ServoStateWord::Lost);
  // A fresh one resumes.
  const ServoOutput back = c.update(poseOf(0.05, 0, 0.7), 3.0, 3.01);
  EXPECT_TRUE(back.publish);
  EXPECT_EQ(back.state, ServoStateWord::Servoing);
  // Time going backwards past the timeout (a looped bag, a sim reset) counts as stale.
  EXPECT_EQ(c.tick(1.0).state, ServoStateWord::Lost);
}

TEST(Servo, BadPosesNeverGiveANonFiniteTwist)
{
  ServoParams p;
  p.desired = ServoParams::defaultDesired();
  PbvsController c(p);
  c.setEnabled(true, 0.0);
  ASSERT_TRUE(c.update(poseOf(0.05, 0, 0.7), 0.0, 0.0).publish);
  Pose nan = poseOf(0.05, 0, 0.7);
  nan.t.x() = std::nan("");
  const ServoOutput lost = c.update(nan, 0.03, 0.03);
  EXPECT_TRUE(lost.publish);
  EXPECT_TRUE(lost.twist.isZero(0.0));
  EXPECT_EQ(lost.state, ServoStateWord::Lost);
  EXPECT_FALSE(c.update(nan, 0.06, 0.06).publish);

  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double specials[] = {std::nan(""), INFINITY, -INFINITY, 1e300, -1e300, 0.0, 1e-300};
  for (int i = 0; i < 2000; ++i)
  {
    Pose x = poseOf(u(rng), u(rng), 0.6 + u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)), 180 * u(rng));
    double* fields[] = {&x.t.x(), &x.t.y(), &x.t.z(), &x.q.x(), &x.q.y(), &x.q.z(), &x.q.w()};
    if (i % 2 == 0)
    {
      *fields[i % 7] = specials[(i / 7) % 7];
    }
    const double t = 0.1 + i * kDt;
    const ServoOutput out = c.update(x, t, t);
    ASSERT_TRUE(out.twist.allFinite()) << i;
    ASSERT_LE(out.twist.head<3>().norm(), p.max_linear_mps + 1e-12);
    ASSERT_LE(out.twist.tail<3>().norm(), p.max_angular_rps + 1e-12);
  }
}

TEST(Servo, DisablingAMovingServoSendsOneZeroTwist)
{
  PbvsController c(defaults());
  c.setEnabled(true, 0.0);
  ASSERT_TRUE(c.update(poseOf(0.05, 0, 0.7), 0.0, 0.0).publish);
  const ServoOutput off = c.setEnabled(false, 0.01);
  EXPECT_TRUE(off.publish);
  EXPECT_TRUE(off.twist.isZero(0.0));
  EXPECT_EQ(off.state, ServoStateWord::Disabled);
  EXPECT_FALSE(c.setEnabled(false, 0.02).publish);
  EXPECT_FALSE(c.update(poseOf(0.05, 0, 0.7), 0.05, 0.05).publish);
}

TEST(Servo, BadParametersAreRefusedByName)
{
  struct Case
  {
    const char* field;
    void (*spoil)(ServoParams&);
  };
  const Case cases[] = {
      {"desired_pose/translation", [](ServoParams& p) { p.desired.t.x() = NAN; }},
      {"desired_pose/translation[2]", [](ServoParams& p) { p.desired.t.z() = -0.5; }},
      {"desired_pose/quaternion", [](ServoParams& p) { p.desired.q.coeffs() << 0, 0, 0, 2; }},
      {"gain/lambda_inf", [](ServoParams& p) { p.gain.lambda_inf = 0.0; }},
      {"gain/lambda_0", [](ServoParams& p) { p.gain.lambda_0 = 0.1; }},  // below lambda_inf
      {"gain/slope_0", [](ServoParams& p) { p.gain.slope_0 = -1.0; }},
      {"max_linear_mps", [](ServoParams& p) { p.max_linear_mps = 0.0; }},
      {"max_angular_rps", [](ServoParams& p) { p.max_angular_rps = INFINITY; }},
      {"pose_timeout_s", [](ServoParams& p) { p.pose_timeout_s = NAN; }},
      {"converged_translation_m", [](ServoParams& p) { p.converged_translation_m = -1.0; }},
      {"converged_rotation_rad", [](ServoParams& p) { p.converged_rotation_rad = 4.0; }},
  };
  for (const Case& k : cases)
  {
    ServoParams p;
    p.desired = ServoParams::defaultDesired();
    k.spoil(p);
    try
    {
      PbvsController c(p);
      ADD_FAILURE() << k.field << " accepted";
    }
    catch (const ConfigError& e)
    {
      EXPECT_NE(std::string(e.what()).find(k.field), std::string::npos) << e.what();
    }
    // A running controller refuses it too and keeps what it had.
    PbvsController c(defaults());
    EXPECT_THROW(c.setParams(p), ConfigError) << k.field;
    EXPECT_EQ(c.params().max_linear_mps, ServoParams().max_linear_mps);
    EXPECT_EQ(c.params().desired.t.z(), 0.6);
  }
}

TEST(Servo, TheCameraMovesAsVpSimulatorCameraMovesIt)
{
  const Pose cMo0 = poseOf(0.05, -0.02, 0.7, Eigen::Vector3d(0.3, 1, 0.2), 20.0);
  vpSimulatorCamera robot;
  robot.setSamplingTime(kDt);
  robot.setMaxTranslationVelocity(10.0);
  robot.setMaxRotationVelocity(10.0);
  const vpHomogeneousMatrix wMo(vpTranslationVector(0.05, -0.02, 0.7),
                                vpQuaternionVector(cMo0.q.x(), cMo0.q.y(), cMo0.q.z(), cMo0.q.w()));
  const vpHomogeneousMatrix wMc;  // the camera starts at the world's origin
  robot.setPosition(wMc);
  Twist v;
  v << 0.03, -0.02, 0.05, 0.1, -0.2, 0.3;
  vpColVector vv(6);
  for (int i = 0; i < 6; ++i)
  {
    vv[i] = v[i];
  }
  Pose ours = cMo0;
  for (int k = 0; k < 30; ++k)
  {
    robot.setVelocity(vpRobot::CAMERA_FRAME, vv);
    ours = applyCameraTwist(ours, v, kDt);
  }
  const vpHomogeneousMatrix cMo = robot.getPosition().inverse() * wMo;
  for (int i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(ours.t[i], cMo[i][3], 1e-9);
  }
  const Eigen::Matrix3d R = ours.q.toRotationMatrix();
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      EXPECT_NEAR(R(i, j), cMo[i][j], 1e-9);
    }
  }
}

TEST(ServoSimulator, LatencyHidingAndSteps)
{
  const ObjectModel model = ObjectModel::loadFile(packageDataFile("config/model_4ball.yaml"));
  ServoSimulatorParams p;
  p.start = poseOf(0.02, 0.01, 0.7);
  p.rate_hz = 30.0;
  p.latency_s = 0.1;  // 3 steps
  p.hide_marker_after_s = 0.2;
  p.render.supersample = 1;
  ServoSimulator sim(model, p);
  Twist v = Twist::Zero();
  v[2] = 0.3;  // towards the marker
  std::vector<Pose> truth{sim.truth()};
  for (int k = 0; k < 5; ++k)
  {
    sim.step(v);
    truth.push_back(sim.truth());
  }
  EXPECT_NEAR(sim.time(), 5 * kDt, 1e-12);
  EXPECT_NEAR(truth[5].t.z(), 0.7 - 0.3 * 5 * kDt, 1e-9);
  const ServoSimulator::Frame f = sim.frame();
  EXPECT_NEAR(f.stamp_s, 2 * kDt, 1e-12);  // seen 3 steps ago
  EXPECT_NEAR(f.truth.t.z(), truth[2].t.z(), 1e-12);
  EXPECT_FALSE(f.marker_hidden);
  ASSERT_EQ(f.left.size(), cv::Size(640, 480));
  for (int k = 0; k < 6; ++k)
  {
    sim.step(Twist::Zero());
  }
  const ServoSimulator::Frame hidden = sim.frame();
  EXPECT_TRUE(hidden.marker_hidden);
  cv::Mat hsv;
  cv::cvtColor(hidden.left, hsv, cv::COLOR_BGR2HSV);
  EXPECT_LT(cv::mean(hsv)[1], 40.0);  // a grey board, no saturated ball in view
  // A NaN twist does not move it; bad parameters are refused by name.
  const Pose before = sim.truth();
  Twist bad = Twist::Zero();
  bad[0] = NAN;
  sim.step(bad);
  EXPECT_TRUE(sim.truth().t.isApprox(before.t));
  p.latency_s = -1.0;
  EXPECT_THROW(
      {
        try
        {
          sim.reset(p);
        }
        catch (const ConfigError& e)
        {
          EXPECT_NE(std::string(e.what()).find("latency_s"), std::string::npos);
          throw;
        }
      },
      ConfigError);
}

TEST(Servo, EyeToHandTheToolMovesAsTheRelativeLawAssumes)
{
  // The law servos tMo as if the tool were a camera: moving the tool by its twist (rotated into the camera's
  // axes) must change tMo exactly as applyCameraTwist changes a camera's view of a marker.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20; ++i)
  {
    const Pose cMt =
        poseOf(0.2 * u(rng), 0.2 * u(rng), 0.7 + 0.2 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)), 60.0 * u(rng));
    const Pose cMo =
        poseOf(0.2 * u(rng), 0.2 * u(rng), 0.7 + 0.2 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)), 60.0 * u(rng));
    Twist v_tool;
    v_tool << 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng), 0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng);
    const Pose moved = applyToolTwist(cMt, rotateTwist(cMt.q, v_tool), kDt);
    const Pose got = relativePose(moved, cMo);
    const Pose want = applyCameraTwist(relativePose(cMt, cMo), v_tool, kDt);
    EXPECT_LT((got.t - want.t).norm(), 1e-9);
    EXPECT_LT(rotationDistance(got.q, want.q), 1e-9);
  }
  Pose bad;
  bad.t.x() = NAN;
  EXPECT_FALSE(relativePose(bad, poseOf(0, 0, 0.7)).t.allFinite());
}

TEST(Servo, EyeToHandConvergesFrom150mmAnd25Degrees)
{
  // A fixed camera: the target 0.7 m ahead, the tool's goal 0.2 m to its left; the tool starts 150 mm and 25
  // degrees off that goal.
  ServoParams p;
  p.eye_to_hand = true;
  const Pose cMo = poseOf(0.10, 0.0, 0.7);
  const Pose goal = poseOf(-0.10, 0.0, 0.7);
  p.desired = relativePose(goal, cMo);
  ASSERT_NO_THROW(p.validate());
  PbvsController c(p);
  c.setEnabled(true, 0.0);
  Pose cMt = poseOf(-0.192, 0.065, 0.8, Eigen::Vector3d(1, 2, 0.5), 25.0);
  ASSERT_NEAR((cMt.t - goal.t).norm(), 0.15, 0.002);
  double converged_at = -1.0;
  for (int k = 0; k * kDt <= 10.0; ++k)
  {
    const ServoOutput out = c.update(relativePose(cMt, cMo), k * kDt, k * kDt);
    ASSERT_TRUE(out.twist.allFinite());
    if (out.state == ServoStateWord::Converged && converged_at < 0.0)
    {
      converged_at = k * kDt;
    }
    cMt = applyToolTwist(cMt, rotateTwist(cMt.q, out.twist), kDt);
  }
  std::cout << "eye-to-hand converged in " << converged_at << " s\n";
  EXPECT_GE(converged_at, 0.0);
  EXPECT_LE(converged_at, 10.0);
  EXPECT_LT((cMt.t - goal.t).norm(), 1e-3);
  EXPECT_LT(rotationDistance(cMt.q, goal.q), 0.0035);
  // desired_relative_pose may put the target anywhere about the tool (z <= 0 too), but must be a pose.
  p.desired.t.z() = -0.3;
  EXPECT_NO_THROW(p.validate());
  p.desired.q.coeffs() *= 2.0;
  try
  {
    p.validate();
    ADD_FAILURE() << "a quaternion of norm 2 was taken";
  }
  catch (const ConfigError& e)
  {
    EXPECT_NE(std::string(e.what()).find("desired_relative_pose"), std::string::npos) << e.what();
  }
}

TEST(ServoSimulator, EyeToHandMovesTheToolBesideAFixedTarget)
{
  const ObjectModel tool = ObjectModel::loadFile(packageDataFile("config/model_tool.yaml"));
  const ObjectModel target = ObjectModel::loadFile(packageDataFile("config/model_4ball.yaml"));
  ServoSimulatorParams p;
  p.eye_to_hand = true;
  p.start = poseOf(-0.1, 0.0, 0.7);
  p.target = poseOf(0.1, 0.0, 0.7);
  EXPECT_THROW(ServoSimulator(tool, p), ConfigError);  // one model is not the eye-to-hand set-up
  ServoSimulator sim(tool, target, p);
  Twist v = Twist::Zero();
  v[0] = -0.3;  // the tool to the left, in the camera's axes
  for (int k = 0; k < 3; ++k)
  {
    sim.step(v);
  }
  const ServoSimulator::Frame f = sim.frame();
  EXPECT_NEAR(f.truth.t.x(), -0.1 - 0.3 * 3 * kDt, 1e-9);
  EXPECT_TRUE(f.target.t.isApprox(p.target.t));
  // Both markers are drawn: the tool's cyan left of the middle, the target's red right of it.
  cv::Mat hsv;
  cv::cvtColor(f.left, hsv, cv::COLOR_BGR2HSV);
  int cyan_left = 0, red_right = 0;
  for (int y = 0; y < hsv.rows; ++y)
  {
    for (int x = 0; x < hsv.cols; ++x)
    {
      const cv::Vec3b h = hsv.at<cv::Vec3b>(y, x);
      if (h[1] < 120 || h[2] < 60)
      {
        continue;
      }
      cyan_left += x < hsv.cols / 2 && h[0] >= 83 && h[0] <= 97;
      red_right += x > hsv.cols / 2 && (h[0] <= 9 || h[0] >= 171);
    }
  }
  EXPECT_GT(cyan_left, 50);
  EXPECT_GT(red_right, 50);
}

TEST(Servo, DefaultsAreTheParameterFileAndReconfigureDefaults)
{
  const ServoParams d;
  const YAML::Node y = YAML::LoadFile(std::string(SGP_SOURCE_DIR) + "/config/servo.yaml");
  EXPECT_EQ(y["gain"]["lambda_0"].as<double>(), d.gain.lambda_0);
  EXPECT_EQ(y["gain"]["lambda_inf"].as<double>(), d.gain.lambda_inf);
  EXPECT_EQ(y["gain"]["slope_0"].as<double>(), d.gain.slope_0);
  EXPECT_EQ(y["max_linear_mps"].as<double>(), d.max_linear_mps);
  EXPECT_EQ(y["max_angular_rps"].as<double>(), d.max_angular_rps);
  EXPECT_EQ(y["pose_timeout_s"].as<double>(), d.pose_timeout_s);
  EXPECT_EQ(y["converged_translation_m"].as<double>(), d.converged_translation_m);
  EXPECT_EQ(y["converged_rotation_rad"].as<double>(), d.converged_rotation_rad);
  EXPECT_EQ(y["desired_pose"]["translation"][2].as<double>(), d.desired.t.z());
  EXPECT_FALSE(y["start_enabled"].as<bool>());

  std::ifstream cfg(std::string(SGP_SOURCE_DIR) + "/cfg/Servo.cfg");
  std::stringstream text;
  text << cfg.rdbuf();
  const std::map<std::string, double> expected = {{"gain_lambda_0", d.gain.lambda_0},
                                                  {"gain_lambda_inf", d.gain.lambda_inf},
                                                  {"gain_slope_0", d.gain.slope_0},
                                                  {"max_linear_mps", d.max_linear_mps},
                                                  {"max_angular_rps", d.max_angular_rps},
                                                  {"pose_timeout_s", d.pose_timeout_s},
                                                  {"converged_translation_m", d.converged_translation_m},
                                                  {"converged_rotation_rad", d.converged_rotation_rad}};
  const std::regex add(R"re(gen\.add\("(\w+)", double_t, 0, "[^"]*", ([-0-9.e]+),)re");
  const std::string s = text.str();
  int seen = 0;
  for (std::sregex_iterator it(s.begin(), s.end(), add), end; it != end; ++it)
  {
    ASSERT_TRUE(expected.count((*it)[1])) << (*it)[1];
    EXPECT_EQ(std::stod((*it)[2]), expected.at((*it)[1])) << (*it)[1];
    ++seen;
  }
  EXPECT_EQ(seen, static_cast<int>(expected.size()));
}
