<!-- The closed loop in simulation: the simulated stereo camera (sim_stereo_camera), the estimator and the PBVS
     servo in one nodelet manager. Lockstep by default: the simulator publishes /clock and steps only when the
     command for its last frame has come, so the loop does not depend on the machine's load.
     The servo starts disabled: `rosservice call /pbvs_servo/enable true` (or start_enabled:=true).
     Poses are "x y z qx qy qz qw": the marker in the camera's optical frame, metres. -->
<launch>
  <arg name="start_pose" default="0.092 -0.065 0.7 0.09446 0.18892 0.04723 0.97630" doc="the marker at the start (150 mm, 25 degrees off the default goal)"/>
  <arg name="desired_pose" default="0 0 0.6 0 0 0 1" doc="the marker at the goal"/>
  <arg name="latency_s" default="0.0" doc="the images show the scene this long ago"/>
  <arg name="hide_marker_after_s" default="-1" doc="a board hides the marker from this simulated time on (-1: never)"/>
  <arg name="lockstep" default="true" doc="publish /clock and step only when the loop has answered"/>
  <arg name="rate" default="30" doc="simulated camera rate, Hz"/>
  <arg name="start_enabled" default="false" doc="enable the servo at start-up"/>
  <arg name="servo_params" default="$(find stereo_ga_pose)/config/servo.yaml"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml" doc="estimator parameters"/>
  <arg name="rviz" default="false"/>

  <param name="/use_sim_time" value="$(arg lockstep)"/>
  <node pkg="nodelet" type="nodelet" name="servo_manager" args="manager" output="screen"/>

  <node pkg="nodelet" type="nodelet" name="sim_stereo_camera" ns="stereo" args="load stereo_ga_pose/SimStereoCameraNodelet /servo_manager" output="screen">
    <param name="start_pose" value="$(arg start_pose)"/>
    <param name="latency_s" value="$(arg latency_s)"/>
    <param name="hide_marker_after_s" value="$(arg hide_marker_after_s)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
    <param name="rate" value="$(arg rate)"/>
    <remap from="/stereo/cmd_vel" to="/pbvs_servo/cmd_vel"/>
    <remap from="/stereo/servo_state" to="/pbvs_servo/state"/>
    <remap from="/stereo/estimate" to="/stereo_ga_pose/estimate"/>
    <remap from="/stereo/ground_truth/pose" to="/ground_truth/pose"/>
  </node>

  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="/stereo"/>
    <arg name="manager" value="/servo_manager"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="tracking" value="true"/>
  </include>

  <node pkg="nodelet" type="nodelet" name="pbvs_servo" args="load stereo_ga_pose/PbvsServoNodelet /servo_manager" output="screen">
    <rosparam command="load" file="$(arg servo_params)"/>
    <param name="desired_pose" value="$(arg desired_pose)"/>
    <param name="start_enabled" value="$(arg start_enabled)"/>
    <remap from="pose" to="/stereo_ga_pose/pose"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find stereo_ga_pose)/config/stereo_ga_pose.rviz"/>
</launch>
