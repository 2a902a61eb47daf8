#include "servo_parameters.h"

#include <cmath>
#include <sstream>
#include <vector>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace
{
std::string where(const ros::NodeHandle& pnh, const std::string& name) { return pnh.resolveName(name); }

bool isNumber(const XmlRpc::XmlRpcValue& v)
{
  return v.getType() == XmlRpc::XmlRpcValue::TypeDouble || v.getType() == XmlRpc::XmlRpcValue::TypeInt;
}

double toNumber(XmlRpc::XmlRpcValue& v)
{
  return v.getType() == XmlRpc::XmlRpcValue::TypeInt ? static_cast<double>(static_cast<int>(v))
                                                     : static_cast<double>(v);
}

std::vector<double> numberList(XmlRpc::XmlRpcValue& v, std::size_t n, const std::string& what)
{
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray || static_cast<std::size_t>(v.size()) != n)
  {
    throw ConfigError(what + " must be a list of " + std::to_string(n) + " numbers");
  }
  std::vector<double> out;
  for (int i = 0; i < v.size(); ++i)
  {
    if (!isNumber(v[i]))
    {
      throw ConfigError(what + "[" + std::to_string(i) + "] is not a number");
    }
    out.push_back(toNumber(v[i]));
  }
  return out;
}

Pose poseFrom(const std::vector<double>& t, const std::vector<double>& q, const std::string& what)
{
  Pose p;
  p.t = Eigen::Vector3d(t[0], t[1], t[2]);
  p.q = Eigen::Quaterniond(q[3], q[0], q[1], q[2]);
  if (!p.t.allFinite() || !p.q.coeffs().allFinite())
  {
    throw ConfigError(what + " is not finite");
  }
  if (std::abs(p.q.norm() - 1.0) > 1e-3)
  {
    std::ostringstream s;
    s << what << ": the quaternion [x, y, z, w] has norm " << p.q.norm() << "; expected 1";
    throw ConfigError(s.str());
  }
  p.q.normalize();
  return p;
}
}  // namespace

Pose readPoseParam(const ros::NodeHandle& pnh, const std::string& name, const Pose& fallback)
{
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v))
  {
    return fallback;
  }
  const std::string what = where(pnh, name);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeString)
  {
    std::istringstream in(static_cast<std::string>(v));
    std::vector<double> n;
    double x;
    while (in >> x)
    {
      n.push_back(x);
    }
    if (!in.eof() || n.size() != 7)
    {
      throw ConfigError(what + " must be 7 numbers \"x y z qx qy qz qw\" (metres; the marker in the camera frame)");
    }
    return poseFrom({n[0], n[1], n[2]}, {n[3], n[4], n[5], n[6]}, what);
  }
  if (v.getType() != XmlRpc::XmlRpcValue::TypeStruct)
  {
    throw ConfigError(what + " must be {translation: [x, y, z], quaternion: [x, y, z, w]} or \"x y z qx qy qz qw\"");
  }
  for (auto it = v.begin(); it != v.end(); ++it)
  {
    if (it->first != "translation" && it->first != "quaternion")
    {
      throw ConfigError(what + " has an unknown key '" + it->first.substr(0, 64) +
                        "' (expected translation and quaternion)");
    }
  }
  if (!v.hasMember("translation") || !v.hasMember("quaternion"))
  {
    throw ConfigError(what + " needs both translation: [x, y, z] and quaternion: [x, y, z, w]");
  }
  const std::vector<double> t = numberList(v["translation"], 3, what + "/translation");
  const std::vector<double> q = numberList(v["quaternion"], 4, what + "/quaternion");
  return poseFrom(t, q, what);
}

double readNumberParam(const ros::NodeHandle& pnh, const std::string& name, double fallback)
{
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v))
  {
    return fallback;
  }
  if (!isNumber(v))
  {
    throw ConfigError(where(pnh, name) + " must be a number");
  }
  return toNumber(v);
}

bool readEyeToHandMode(const ros::NodeHandle& pnh)
{
  XmlRpc::XmlRpcValue mode;
  if (!pnh.getParam("mode", mode))
  {
    return false;
  }
  if (mode.getType() != XmlRpc::XmlRpcValue::TypeString ||
      (static_cast<std::string>(mode) != "eye_in_hand" && static_cast<std::string>(mode) != "eye_to_hand"))
  {
    throw ConfigError(where(pnh, "mode") +
                      " must be 'eye_in_hand' (the camera moves) or 'eye_to_hand' (a fixed camera watches the tool "
                      "marker and the target)");
  }
  return static_cast<std::string>(mode) == "eye_to_hand";
}

ServoParams readServoParams(const ros::NodeHandle& pnh)
{
  ServoParams p;
  p.eye_to_hand = readEyeToHandMode(pnh);
  if (p.eye_to_hand)
  {
    // No default: a goal made up here would drive the tool somewhere nobody asked for.
    if (!pnh.hasParam("desired_relative_pose"))
    {
      throw ConfigError(where(pnh, "desired_relative_pose") +
                        " is not set: eye_to_hand needs the target's pose in the tool marker's frame at the goal");
    }
    p.desired = readPoseParam(pnh, "desired_relative_pose", Pose());
  }
  else
  {
    if (pnh.hasParam("desired_relative_pose"))
    {
      throw ConfigError(where(pnh, "desired_relative_pose") +
                        " is the eye_to_hand goal; this servo is eye_in_hand (set ~mode: eye_to_hand, or use "
                        "~desired_pose)");
    }
    p.desired = readPoseParam(pnh, "desired_pose", ServoParams::defaultDesired());
  }
  XmlRpc::XmlRpcValue gain;
  if (pnh.getParam("gain", gain))
  {
    if (gain.getType() != XmlRpc::XmlRpcValue::TypeStruct)
    {
      throw ConfigError(where(pnh, "gain") + " must be a map {lambda_0, lambda_inf, slope_0}");
    }
    for (auto it = gain.begin(); it != gain.end(); ++it)
    {
      if (it->first != "lambda_0" && it->first != "lambda_inf" && it->first != "slope_0")
      {
        throw ConfigError(where(pnh, "gain") + " has an unknown key '" + it->first.substr(0, 64) +
                          "' (expected lambda_0, lambda_inf, slope_0)");
      }
    }
  }
  p.gain.lambda_0 = readNumberParam(pnh, "gain/lambda_0", p.gain.lambda_0);
  p.gain.lambda_inf = readNumberParam(pnh, "gain/lambda_inf", p.gain.lambda_inf);
  p.gain.slope_0 = readNumberParam(pnh, "gain/slope_0", p.gain.slope_0);
  p.max_linear_mps = readNumberParam(pnh, "max_linear_mps", p.max_linear_mps);
  p.max_angular_rps = readNumberParam(pnh, "max_angular_rps", p.max_angular_rps);
  p.pose_timeout_s = readNumberParam(pnh, "pose_timeout_s", p.pose_timeout_s);
  p.converged_translation_m = readNumberParam(pnh, "converged_translation_m", p.converged_translation_m);
  p.converged_rotation_rad = readNumberParam(pnh, "converged_rotation_rad", p.converged_rotation_rad);
  try
  {
    p.validate();
  }
  catch (const ConfigError& e)
  {
    throw ConfigError(std::string(e.what()) + " (under " + pnh.getNamespace() + ")");
  }
  return p;
}

ServoConfig toServoConfig(const ServoParams& p)
{
  ServoConfig c = ServoConfig::__getDefault__();
  c.gain_lambda_0 = p.gain.lambda_0;
  c.gain_lambda_inf = p.gain.lambda_inf;
  c.gain_slope_0 = p.gain.slope_0;
  c.max_linear_mps = p.max_linear_mps;
  c.max_angular_rps = p.max_angular_rps;
  c.pose_timeout_s = p.pose_timeout_s;
  c.converged_translation_m = p.converged_translation_m;
  c.converged_rotation_rad = p.converged_rotation_rad;
  return c;
}

ServoParams fromServoConfig(const ServoConfig& c, ServoParams p)
{
  p.gain.lambda_0 = c.gain_lambda_0;
  p.gain.lambda_inf = c.gain_lambda_inf;
  p.gain.slope_0 = c.gain_slope_0;
  p.max_linear_mps = c.max_linear_mps;
  p.max_angular_rps = c.max_angular_rps;
  p.pose_timeout_s = c.pose_timeout_s;
  p.converged_translation_m = c.converged_translation_m;
  p.converged_rotation_rad = c.converged_rotation_rad;
  return p;
}

}  // namespace stereo_ga_pose
