// The closed-loop simulator's stepping (ROS-free). Eye-in-hand: a stereo camera that moves under a velocity
// command in front of a static marker; the state is the marker's pose in the camera frame, and each step
// integrates the camera-frame twist with the exponential map (as vpSimulatorCamera does). Eye-to-hand: the camera
// stays and a tool marker moves under the command (the tool's twist in the camera's axes, applyToolTwist) beside a
// static target marker. The renderer draws the pair the camera saw `latency_s` ago; from `hide_marker_after_s` on,
// a board in front of the camera hides the markers.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <opencv2/core.hpp>

#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

namespace stereo_ga_pose
{
struct ServoSimulatorParams
{
  Pose start;                         // the marker (eye-to-hand: the tool marker) in the camera frame at t = 0
  bool eye_to_hand = false;           // the camera stays; the tool marker moves
  Pose target;                        // eye-to-hand: the target marker in the camera frame (it never moves)
  double rate_hz = 30.0;              // steps (frames) per second
  double latency_s = 0.0;             // the images show the scene this long ago (rounded to whole steps)
  double hide_marker_after_s = -1.0;  // < 0: never
  RenderOptions render;               // the rig and the scene (noise, light, shading)
  std::uint64_t seed = 1;             // pixel noise seeds: seed * 1000003 + step

  /// Throws ConfigError naming the first bad field.
  void validate() const;
};

class ServoSimulator
{
 public:
  struct Frame
  {
    cv::Mat left, right;   // BGR8, rectified (the renderer's ideal rig)
    double stamp_s = 0.0;  // when these images were taken: time() - latency
    Pose truth;            // the marker (eye-to-hand: the tool marker) in the camera frame at stamp_s
    Pose target;           // eye-to-hand: the target marker in the camera frame
    bool marker_hidden = false;
  };

  /// Eye-in-hand (params.eye_to_hand false).
  ServoSimulator(const ObjectModel& model, const ServoSimulatorParams& params);
  /// Eye-to-hand: `tool` moves, `target` stays (params.eye_to_hand must be true).
  ServoSimulator(const ObjectModel& tool, const ObjectModel& target, const ServoSimulatorParams& params);

  /// Starts again from `params` (the start pose, latency, hiding) at time 0.
  void reset(const ServoSimulatorParams& params);
  /// Moves the camera (eye-to-hand: the tool) by `twist` (vx, vy, vz, wx, wy, wz; m/s, rad/s; the camera's axes)
  /// for one step.
  void step(const Eigen::Matrix<double, 6, 1>& twist);
  /// Renders the pair of the current step (seen `latency_s` ago).
  Frame frame() const;

  double time() const { return static_cast<double>(step_) / params_.rate_hz; }
  double dt() const { return 1.0 / params_.rate_hz; }
  const Pose& truth() const { return history_.back(); }
  const StereoRenderer& renderer() const { return renderer_; }
  const ServoSimulatorParams& params() const { return params_; }

 private:
  int latencySteps() const;

  ServoSimulatorParams params_;
  std::vector<ObjectModel> models_;  // eye-to-hand: the tool's, the target's
  mutable StereoRenderer renderer_;  // eye-to-hand: its scene is both markers, set per frame
  std::deque<Pose> history_;         // the last latencySteps() + 1 states, newest last
  long step_ = 0;
};

}  // namespace stereo_ga_pose
