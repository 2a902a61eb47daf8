#include "stereo_ga_pose/control/pbvs_controller.h"

#include <visp3/core/vpExponentialMap.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpQuaternionVector.h>
#include <visp3/core/vpTranslationVector.h>
#include <visp3/visual_features/vpFeatureThetaU.h>
#include <visp3/visual_features/vpFeatureTranslation.h>
#include <visp3/vs/vpAdaptiveGain.h>
#include <visp3/vs/vpServo.h>

#include <cmath>
#include <sstream>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace
{
vpHomogeneousMatrix toVisp(const Pose& p)
{
  const Eigen::Quaterniond q = p.q.normalized();
  return vpHomogeneousMatrix(vpTranslationVector(p.t.x(), p.t.y(), p.t.z()),
                             vpQuaternionVector(q.x(), q.y(), q.z(), q.w()));
}

Pose fromVisp(const vpHomogeneousMatrix& M)
{
  Pose p;
  const vpTranslationVector t = M.getTranslationVector();
  vpQuaternionVector q;
  M.extract(q);
  p.t = Eigen::Vector3d(t[0], t[1], t[2]);
  p.q = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
  return p;
}

bool finite(const Pose& p) { return p.t.allFinite() && p.q.coeffs().allFinite(); }

std::string number(double v)
{
  std::ostringstream s;
  s << v;
  return s.str();
}

void requireRange(const char* field, double v, double lo, double hi, bool lo_open = false)
{
  if (!std::isfinite(v) || v > hi || (lo_open ? v <= lo : v < lo))
  {
    throw ConfigError("servo parameter " + std::string(field) + " is " + number(v) + "; expected a value in " +
                      (lo_open ? "(" : "[") + number(lo) + ", " + number(hi) + "]");
  }
}
}  // namespace

const char* toString(ServoStateWord s)
{
  switch (s)
  {
    case ServoStateWord::Disabled:
      return "disabled";
    case ServoStateWord::Servoing:
      return "servoing";
    case ServoStateWord::Converged:
      return "converged";
    case ServoStateWord::Lost:
      return "lost";
  }
  return "?";
}

Pose ServoParams::defaultDesired()
{
  Pose p;
  p.t = Eigen::Vector3d(0.0, 0.0, 0.6);
  return p;
}

void ServoParams::validate() const
{
  const std::string name = eye_to_hand ? "desired_relative_pose" : "desired_pose";
  if (!desired.t.allFinite())
  {
    throw ConfigError("servo parameter " + name + "/translation is not finite");
  }
  if (eye_to_hand)
  {
    requireRange("desired_relative_pose/translation (its length)", desired.t.norm(), 0.0, 100.0);
  }
  else
  {
    requireRange("desired_pose/translation[2] (z, the marker's distance ahead)", desired.t.z(), 0.0, 100.0, true);
  }
  const double qn = desired.q.coeffs().norm();
  if (!std::isfinite(qn) || std::abs(qn - 1.0) > 1e-3)
  {
    throw ConfigError("servo parameter " + name + "/quaternion has norm " + number(qn) +
                      "; expected a unit quaternion [x, y, z, w]");
  }
  requireRange("gain/lambda_inf", gain.lambda_inf, 0.0, 50.0, true);
  requireRange("gain/lambda_0", gain.lambda_0, gain.lambda_inf, 50.0);
  requireRange("gain/slope_0", gain.slope_0, 0.0, 1000.0);
  requireRange("max_linear_mps", max_linear_mps, 0.0, 10.0, true);
  requireRange("max_angular_rps", max_angular_rps, 0.0, 10.0, true);
  requireRange("pose_timeout_s", pose_timeout_s, 0.0, 10.0, true);
  requireRange("converged_translation_m", converged_translation_m, 0.0, 1.0, true);
  requireRange("converged_rotation_rad", converged_rotation_rad, 0.0, M_PI, true);
}

// The features live beside the task: vpServo keeps pointers to them.
struct PbvsController::Law
{
  vpFeatureTranslation t{vpFeatureTranslation::cdMc};
  vpFeatureThetaU tu{vpFeatureThetaU::cdRc};
  vpFeatureTranslation t_goal{vpFeatureTranslation::cdMc};  // zero: cdMc = identity at the goal
  vpFeatureThetaU tu_goal{vpFeatureThetaU::cdRc};
  vpServo task;
  vpHomogeneousMatrix cdMo;

  explicit Law(const ServoParams& p) : cdMo(toVisp(p.desired))
  {
    task.setServo(vpServo::EYEINHAND_CAMERA);
    task.setInteractionMatrixType(vpServo::CURRENT);
    if (p.gain.lambda_0 == p.gain.lambda_inf || p.gain.slope_0 == 0.0)
    {
      task.setLambda(vpAdaptiveGain(p.gain.lambda_inf));  // constant
    }
    else
    {
      task.setLambda(vpAdaptiveGain(p.gain.lambda_0, p.gain.lambda_inf, p.gain.slope_0));
    }
    task.addFeature(t, t_goal);
    task.addFeature(tu, tu_goal);
  }

  Eigen::Matrix<double, 6, 1> velocity(const Pose& cMo)
  {
    const vpHomogeneousMatrix cdMc = cdMo * toVisp(cMo).inverse();
    t.buildFrom(cdMc);
    tu.buildFrom(cdMc);
    const vpColVector v = task.computeControlLaw();
    Eigen::Matrix<double, 6, 1> out;
    for (int i = 0; i < 6; ++i)
    {
      out[i] = v[i];
    }
    return out;
  }
};

PbvsController::PbvsController(const ServoParams& params) : params_(params)
{
  params_.validate();
  law_ = std::make_unique<Law>(params_);
  last_ = report();
}

PbvsController::~PbvsController() = default;

void PbvsController::setParams(const ServoParams& params)
{
  params.validate();
  params_ = params;
  law_ = std::make_unique<Law>(params_);
}

ServoOutput PbvsController::report() const
{
  ServoOutput o;
  o.enabled = enabled_;
  o.state = last_.state;
  o.translation_error_m = last_.translation_error_m;
  o.rotation_error_rad = last_.rotation_error_rad;
  o.pose_fresh = last_.pose_fresh;
  o.reason = last_.reason;
  return o;
}

ServoOutput PbvsController::stop(ServoStateWord word, const std::string& reason)
{
  ServoOutput o = report();
  o.state = word;
  o.reason = reason;
  o.pose_fresh = false;
  o.publish = nonzero_sent_;  // one zero twist after a moving one, then nothing
  nonzero_sent_ = false;
  last_ = o;
  return o;
}

ServoOutput PbvsController::setEnabled(bool enabled, double now_s)
{
  if (!enabled)
  {
    enabled_ = false;
    return stop(ServoStateWord::Disabled, "disabled");
  }
  enabled_ = true;
  if (!have_pose_ || !(std::abs(now_s - last_stamp_s_) <= params_.pose_timeout_s))
  {
    return stop(ServoStateWord::Lost, have_pose_ ? "the last pose is stale" : "no pose yet");
  }
  last_.enabled = true;
  return report();  // servoing starts with the next pose
}

ServoOutput PbvsController::update(const Pose& cMo, double stamp_s, double now_s)
{
  if (!finite(cMo) || !std::isfinite(stamp_s))
  {
    return stop(enabled_ ? ServoStateWord::Lost : ServoStateWord::Disabled, "the pose is not finite");
  }
  const double qn = cMo.q.coeffs().norm();
  const bool behind =
      !params_.eye_to_hand && cMo.t.z() <= 0.0;  // eye-to-hand: the target may be anywhere about the tool
  if (std::abs(qn - 1.0) > 0.01 || behind)
  {
    return stop(enabled_ ? ServoStateWord::Lost : ServoStateWord::Disabled,
                behind ? "the pose puts the marker behind the camera" : "the pose's quaternion is not unit");
  }
  const double age = now_s - stamp_s;
  if (!(std::abs(age) <= params_.pose_timeout_s))
  {
    return stop(enabled_ ? ServoStateWord::Lost : ServoStateWord::Disabled,
                "the pose is " + number(age) + " s old (pose_timeout_s " + number(params_.pose_timeout_s) + ")");
  }
  have_pose_ = true;
  last_stamp_s_ = stamp_s;
  Pose measured = cMo;
  measured.q.normalize();

  ServoOutput o;
  o.enabled = enabled_;
  o.pose_fresh = true;
  o.translation_error_m = (measured.t - params_.desired.t).norm();
  o.rotation_error_rad = rotationDistance(measured.q, params_.desired.q.normalized());
  const bool converged = o.translation_error_m <= params_.converged_translation_m &&
                         o.rotation_error_rad <= params_.converged_rotation_rad;
  if (!enabled_)
  {
    o.state = ServoStateWord::Disabled;
    o.reason = "disabled";
    last_ = o;
    return o;
  }
  Eigen::Matrix<double, 6, 1> v = law_->velocity(measured);
  if (!v.allFinite())
  {
    return stop(ServoStateWord::Lost, "the control law gave a non-finite twist");
  }
  const double scale =
      std::max({1.0, v.head<3>().norm() / params_.max_linear_mps, v.tail<3>().norm() / params_.max_angular_rps});
  o.saturated = scale > 1.0;
  o.twist = v / scale;
  o.publish = true;
  o.state = converged ? ServoStateWord::Converged : ServoStateWord::Servoing;
  nonzero_sent_ = !o.twist.isZero(0.0);
  last_ = o;
  return o;
}

ServoOutput PbvsController::tick(double now_s)
{
  if (!enabled_)
  {
    ServoOutput o = report();
    o.pose_fresh = have_pose_ && std::abs(now_s - last_stamp_s_) <= params_.pose_timeout_s;
    return o;
  }
  if (!have_pose_)
  {
    return stop(ServoStateWord::Lost, "no pose yet");
  }
  const double age = now_s - last_stamp_s_;
  if (!(std::abs(age) <= params_.pose_timeout_s))
  {
    return stop(ServoStateWord::Lost,
                "no pose for " + number(age) + " s (pose_timeout_s " + number(params_.pose_timeout_s) + ")");
  }
  ServoOutput o = last_;
  o.publish = false;
  return o;
}

Pose applyCameraTwist(const Pose& cMo, const Eigen::Matrix<double, 6, 1>& twist, double dt)
{
  vpColVector v(6);
  for (int i = 0; i < 6; ++i)
  {
    v[i] = twist[i];
  }
  const vpHomogeneousMatrix c0Mc1 = vpExponentialMap::direct(v, dt);
  return fromVisp(c0Mc1.inverse() * toVisp(cMo));
}

Pose relativePose(const Pose& cMt, const Pose& cMo)
{
  if (!finite(cMt) || !finite(cMo) || cMt.q.norm() < 0.5)
  {
    Pose bad;
    bad.t.setConstant(std::nan(""));  // the controller counts a non-finite pose as lost
    return bad;
  }
  return fromVisp(toVisp(cMt).inverse() * toVisp(cMo));
}

Eigen::Matrix<double, 6, 1> rotateTwist(const Eigen::Quaterniond& q, const Eigen::Matrix<double, 6, 1>& twist)
{
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  Eigen::Matrix<double, 6, 1> out;
  out.head<3>() = R * twist.head<3>();
  out.tail<3>() = R * twist.tail<3>();
  return out;
}

Pose applyToolTwist(const Pose& cMt, const Eigen::Matrix<double, 6, 1>& twist, double dt)
{
  // The tool's own twist (in its axes) moves it as a camera-frame twist moves a camera, seen from the other side:
  // tMc' = exp(v_t dt)^-1 * tMc, so cMt' = cMt * exp(v_t dt).
  const Eigen::Matrix<double, 6, 1> in_tool = rotateTwist(cMt.q.conjugate(), twist);
  vpColVector v(6);
  for (int i = 0; i < 6; ++i)
  {
    v[i] = in_tool[i];
  }
  return fromVisp(toVisp(cMt) * vpExponentialMap::direct(v, dt));
}

}  // namespace stereo_ga_pose
