# The PBVS servo's state (servo ~state), published with every pose, on every change, and at 10 Hz.
std_msgs/Header header            # stamp of the pose it was computed from (or of the check that found it stale)
string DISABLED=disabled          # ~enable not called (the servo starts so), or disabled again: nothing commanded
string SERVOING=servoing          # a fresh pose, the error above the convergence thresholds
string CONVERGED=converged        # a fresh pose, within ~converged_translation_m and ~converged_rotation_rad
string LOST=lost                  # enabled, but the pose is stale or bad: one zero twist went out, then nothing
string state
bool enabled
bool pose_fresh                   # the last pose is younger than ~pose_timeout_s
float64 translation_error         # m: |t - t_desired| of the marker in the camera frame (NaN before a pose)
float64 rotation_error            # rad: angle between the marker's orientation and the desired one
geometry_msgs/Twist command       # the last twist sent on ~cmd_vel (camera optical frame), zero when stopped
bool saturated                    # the law asked for more than ~max_linear_mps or ~max_angular_rps: scaled down
string reason                     # why it is not servoing (empty while it is)
