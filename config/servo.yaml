# PBVS servo parameters (stereo_ga_pose/PbvsServoNodelet), loaded by launch/servo.launch and
# launch/servo_sim.launch. Every key is optional; the values here are the defaults. Units: metres, seconds,
# radians. The gains and limits are also live through dynamic_reconfigure (gain_lambda_0, ...).

# The marker in the camera's optical frame at the goal (x right, y down, z ahead). Also accepted as a string
# "x y z qx qy qz qw". Default: 0.6 m straight ahead, facing the camera.
desired_pose:
  translation: [0.0, 0.0, 0.6]
  quaternion: [0.0, 0.0, 0.0, 1.0]   # x, y, z, w

# vpAdaptiveGain: lambda_0 at zero error, lambda_inf at large error, slope_0 the slope at zero (1/s).
gain:
  lambda_0: 1.5
  lambda_inf: 0.5
  slope_0: 15.0

max_linear_mps: 0.1        # the twist is scaled down as a whole (direction kept) so |v| stays under this
max_angular_rps: 0.5       # ... and |w| under this
pose_timeout_s: 0.2        # a pose older than this stops the servo: one zero twist, then nothing
converged_translation_m: 0.001
converged_rotation_rad: 0.0035   # 0.2 degrees

# The frame cmd_vel is given in: empty = the pose's frame (the camera's optical frame). Otherwise the camera's
# velocity is rotated into this frame through tf (e.g. base_link for an arm's Cartesian velocity controller).
output_frame: ""

# The servo starts disabled; call ~enable (std_srvs/SetBool) to start it. true enables it at start-up.
start_enabled: false
