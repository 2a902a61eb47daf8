// Position-based visual servoing (ROS-free). Eye-in-hand: the marker's measured pose in the camera frame in, the
// camera's velocity twist out. Eye-to-hand (a fixed camera watching a tool marker and a target marker): the
// target's pose in the tool's frame (relativePose) in, the tool's velocity twist in the tool's axes out, which
// rotateTwist turns into the camera's axes; the law is the same, with the tool in the camera's place. The control law
// is ViSP's vpServo on vpFeatureTranslation (cdMc) and vpFeatureThetaU (cdRc) with a vpAdaptiveGain, as in ViSP's
// tutorial-simu-pbvs; around it the safety a servo needs: it starts disabled, a stale or bad pose stops it (one zero
// twist, then nothing), the twist is scaled down to the speed limits, and no NaN ever leaves it.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "stereo_ga_pose/core/pose.h"

namespace stereo_ga_pose
{
/// vpAdaptiveGain(lambda_0, lambda_inf, slope_0): the gain is lambda_0 at zero error, falls towards lambda_inf as
/// the error grows, and slope_0 is its slope at zero (1/s per unit of the error's infinity norm).
struct ServoGain
{
  double lambda_0 = 1.5;
  double lambda_inf = 0.5;
  double slope_0 = 15.0;
};

struct ServoParams
{
  /// Eye-in-hand: the marker in the camera's optical frame at the goal (cdMo, ~desired_pose). Eye-to-hand: the
  /// target in the tool marker's frame at the goal (tdMo, ~desired_relative_pose).
  Pose desired = defaultDesired();
  bool eye_to_hand = false;
  ServoGain gain;
  double max_linear_mps = 0.1;   // the twist is scaled (as a whole, so its direction holds) to keep |v| under this
  double max_angular_rps = 0.5;  // ... and |w| under this
  double pose_timeout_s = 0.2;   // a pose older than this (by its stamp) is stale: the servo stops
  double converged_translation_m = 0.001;
  double converged_rotation_rad = 0.0035;  // 0.2 degrees

  /// The default desired pose: the marker 0.6 m straight ahead, facing the camera.
  static Pose defaultDesired();
  /// Throws ConfigError naming the first bad field (non-finite, out of range, a quaternion that is not unit).
  void validate() const;
};

enum class ServoStateWord
{
  Disabled,   // enable() not called, or disabled again: nothing is commanded
  Servoing,   // a fresh pose, the error above the convergence thresholds
  Converged,  // a fresh pose, the error within both thresholds (the small twist still goes out)
  Lost,       // enabled, but the pose is stale or was bad: a zero twist went out once
};
const char* toString(ServoStateWord s);

/// What one update decided.
struct ServoOutput
{
  /// Whether `twist` must be sent now (false: send nothing; the last command sent was already a zero twist).
  bool publish = false;
  /// (vx, vy, vz, wx, wy, wz): the camera's velocity in its own optical frame, m/s and rad/s; finite always.
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();
  ServoStateWord state = ServoStateWord::Disabled;
  bool enabled = false;
  bool pose_fresh = false;
  /// The last fresh pose against the goal: |t - t_desired| (m) and the rotation angle between them (rad);
  /// NaN before the first pose.
  double translation_error_m = std::nan("");
  double rotation_error_rad = std::nan("");
  bool saturated = false;  // the law asked for more than a limit and the twist was scaled down
  std::string reason;      // why the servo is not servoing (empty while it is)
};

class PbvsController
{
 public:
  /// Throws ConfigError (validate()) on bad parameters. The controller starts disabled.
  explicit PbvsController(const ServoParams& params);
  ~PbvsController();
  PbvsController(const PbvsController&) = delete;
  PbvsController& operator=(const PbvsController&) = delete;

  /// Takes new parameters when they are valid; otherwise throws ConfigError and changes nothing (a shell then
  /// disables the servo: setEnabled(false, now)).
  void setParams(const ServoParams& params);
  const ServoParams& params() const { return params_; }

  /// Enables or disables. Disabling returns a zero twist to send (once) when a non-zero one went out last.
  ServoOutput setEnabled(bool enabled, double now_s);
  bool enabled() const { return enabled_; }

  /// A pose measured at `stamp_s`, handled at `now_s` (the same clock). A non-finite pose, a quaternion far
  /// from unit, or a stamp older than pose_timeout_s (or as far in the future) counts as a lost pose.
  ServoOutput update(const Pose& cMo, double stamp_s, double now_s);
  /// No pose arrived: call it periodically (at several times the pose timeout's rate). Once the last pose is
  /// older than pose_timeout_s it returns one zero twist to send, and the state `Lost`.
  ServoOutput tick(double now_s);

  /// The state the last call left.
  const ServoOutput& last() const { return last_; }

 private:
  ServoOutput stop(ServoStateWord word, const std::string& reason);
  ServoOutput report() const;

  struct Law;  // ViSP's objects, kept out of this header
  ServoParams params_;
  std::unique_ptr<Law> law_;
  bool enabled_ = false;
  bool have_pose_ = false;
  double last_stamp_s_ = 0.0;
  bool nonzero_sent_ = false;  // the last twist sent was not zero: stopping must send a zero once
  ServoOutput last_;
};

/// Eye-to-hand: the target's pose in the tool's frame from both poses in the camera frame, tMo = cMt^-1 * cMo.
Pose relativePose(const Pose& cMt, const Pose& cMo);
/// The twist (an origin's velocity, the angular velocity) re-expressed in the axes rotated by `q` from its own:
/// with q = cRt, a tool twist in the tool's axes becomes the same motion in the camera's axes.
Eigen::Matrix<double, 6, 1> rotateTwist(const Eigen::Quaterniond& q, const Eigen::Matrix<double, 6, 1>& twist);
/// Moves a tool seen by a fixed camera: `twist` is the tool's (its origin's velocity, its angular velocity) in the
/// camera's axes, applied for dt with the exponential map in the tool's frame, cMt' = cMt * exp(cRt^T twist dt).
Pose applyToolTwist(const Pose& cMt, const Eigen::Matrix<double, 6, 1>& twist, double dt);

/// Applies a camera-frame twist for dt seconds to the marker's pose in the camera frame, with the exponential
/// map (vpExponentialMap::direct), as vpSimulatorCamera moves its camera: cMo' = exp(v dt)^-1 * cMo.
Pose applyCameraTwist(const Pose& cMo, const Eigen::Matrix<double, 6, 1>& twist, double dt);

}  // namespace stereo_ga_pose
