#include "stereo_ga_pose/render/servo_simulator.h"

#include <cmath>
#include <sstream>

#include "stereo_ga_pose/control/pbvs_controller.h"
#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace
{
std::string number(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

void ServoSimulatorParams::validate() const
{
  if (!start.t.allFinite() || !start.q.coeffs().allFinite() || start.t.z() <= 0.0)
  {
    throw ConfigError("simulator parameter start_pose: the translation must be finite with z > 0 (the marker ahead)");
  }
  if (std::abs(start.q.norm() - 1.0) > 1e-3)
  {
    throw ConfigError("simulator parameter start_pose/quaternion has norm " + number(start.q.norm()) +
                      "; expected a unit quaternion [x, y, z, w]");
  }
  if (!(rate_hz >= 1.0 && rate_hz <= 1000.0))
  {
    throw ConfigError("simulator parameter rate is " + number(rate_hz) + " Hz; expected 1 to 1000");
  }
  if (!(latency_s >= 0.0 && latency_s <= 5.0))
  {
    throw ConfigError("simulator parameter latency_s is " + number(latency_s) + "; expected 0 to 5 s");
  }
  if (eye_to_hand && (!target.t.allFinite() || !target.q.coeffs().allFinite() || target.t.z() <= 0.0 ||
                      std::abs(target.q.norm() - 1.0) > 1e-3))
  {
    throw ConfigError(
        "simulator parameter target_pose: the translation must be finite with z > 0 and the quaternion "
        "[x, y, z, w] unit");
  }
  if (!std::isfinite(hide_marker_after_s))
  {
    throw ConfigError("simulator parameter hide_marker_after_s is not finite (< 0: never hide)");
  }
}

ServoSimulator::ServoSimulator(const ObjectModel& model, const ServoSimulatorParams& params)
    : params_(params), renderer_(model, params.render)
{
  if (params.eye_to_hand)
  {
    throw ConfigError("simulator: eye-to-hand needs the tool's model and the target's");
  }
  reset(params);
}

ServoSimulator::ServoSimulator(const ObjectModel& tool, const ObjectModel& target, const ServoSimulatorParams& params)
    : params_(params), models_{tool, target}, renderer_(tool, params.render)
{
  if (!params.eye_to_hand)
  {
    throw ConfigError("simulator: two models are the eye-to-hand set-up (eye_to_hand must be true)");
  }
  reset(params);
}

void ServoSimulator::reset(const ServoSimulatorParams& params)
{
  params.validate();
  if (params.eye_to_hand != params_.eye_to_hand)
  {
    throw ConfigError("simulator: the mode (eye-in-hand or eye-to-hand) is fixed at start");
  }
  const RenderOptions render = params_.render;  // the rig is fixed at construction
  params_ = params;
  params_.render = render;
  params_.target.q.normalize();
  params_.start.q.normalize();
  step_ = 0;
  history_.assign(static_cast<std::size_t>(latencySteps()) + 1, params_.start);
}

int ServoSimulator::latencySteps() const { return static_cast<int>(std::lround(params_.latency_s * params_.rate_hz)); }

void ServoSimulator::step(const Eigen::Matrix<double, 6, 1>& twist)
{
  const Eigen::Matrix<double, 6, 1> v = twist.allFinite() ? twist : Eigen::Matrix<double, 6, 1>::Zero();
  history_.push_back(params_.eye_to_hand ? applyToolTwist(history_.back(), v, dt())
                                         : applyCameraTwist(history_.back(), v, dt()));
  while (history_.size() > static_cast<std::size_t>(latencySteps()) + 1)
  {
    history_.pop_front();
  }
  ++step_;
}

ServoSimulator::Frame ServoSimulator::frame() const
{
  Frame f;
  f.stamp_s = time() - latencySteps() * dt();
  f.truth = history_.front();
  f.marker_hidden = params_.hide_marker_after_s >= 0.0 && f.stamp_s >= params_.hide_marker_after_s;
  SceneExtras extras;
  if (f.marker_hidden)
  {
    extras.occluders.push_back({0.12, -10.0, 10.0, -10.0, 10.0});  // a board filling the view, 12 cm ahead
  }
  const std::uint64_t seed = params_.seed * 1000003ULL + static_cast<std::uint64_t>(step_);
  if (params_.eye_to_hand)
  {
    f.target = params_.target;
    renderer_.setModel(sceneModel(models_, {f.truth, f.target}));
    renderer_.render(Pose(), extras, seed, &f.left, &f.right);
  }
  else
  {
    renderer_.render(f.truth, extras, seed, &f.left, &f.right);
  }
  return f;
}

}  // namespace stereo_ga_pose
