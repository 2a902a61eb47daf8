<!-- Eye-to-hand servoing in simulation: a fixed simulated stereo camera watches a tool marker (config/model_tool.yaml,
     moved by the command) and a target marker (config/model_4ball.yaml, fixed); one estimator finds both (~models)
     and the servo (~mode: eye_to_hand) drives the target's pose in the tool's frame to desired_relative_pose. All in
     one nodelet manager, lockstep on /clock by default. The servo starts disabled:
     `rosservice call /pbvs_servo/enable true` (or start_enabled:=true).
     Poses are "x y z qx qy qz qw", metres: start_pose and target_pose in the camera's optical frame,
     desired_relative_pose the target in the tool marker's frame. -->
<launch>
  <arg name="start_pose" default="-0.192 0.065 0.8 0.09446 0.18892 0.04723 0.97630" doc="the tool marker at the start (150 mm, 25 degrees off its goal)"/>
  <arg name="target_pose" default="0.1 0 0.7 0 0 0 1" doc="the target marker (it never moves)"/>
  <arg name="desired_relative_pose" default="0.2 0 0 0 0 0 1" doc="the target in the tool's frame at the goal (here: the tool 0.2 m left of the target, parallel)"/>
  <arg name="latency_s" default="0.0" doc="the images show the scene this long ago"/>
  <arg name="hide_marker_after_s" default="-1" doc="a board hides both markers from this simulated time on (-1: never)"/>
  <arg name="lockstep" default="true" doc="publish /clock and step only when the loop has answered"/>
  <arg name="rate" default="30" doc="simulated camera rate, Hz"/>
  <arg name="start_enabled" default="false" doc="enable the servo at start-up"/>
  <arg name="servo_params" default="$(find stereo_ga_pose)/config/servo.yaml"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml" doc="estimator parameters"/>
  <arg name="tool_model" default="$(find stereo_ga_pose)/config/model_tool.yaml"/>
  <arg name="target_model" default="$(find stereo_ga_pose)/config/model_4ball.yaml"/>
  <arg name="rviz" default="false"/>

  <param name="/use_sim_time" value="$(arg lockstep)"/>
  <node pkg="nodelet" type="nodelet" name="servo_manager" args="manager" output="screen"/>

  <node pkg="nodelet" type="nodelet" name="sim_stereo_camera" ns="stereo" args="load stereo_ga_pose/SimStereoCameraNodelet /servo_manager" output="screen">
    <param name="mode" value="eye_to_hand"/>
    <param name="model" value="$(arg tool_model)"/>
    <param name="target_model" value="$(arg target_model)"/>
    <param name="start_pose" value="$(arg start_pose)"/>
    <param name="target_pose" value="$(arg target_pose)"/>
    <param name="latency_s" value="$(arg latency_s)"/>
    <param name="hide_marker_after_s" value="$(arg hide_marker_after_s)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
    <param name="rate" value="$(arg rate)"/>
    <remap from="/stereo/cmd_vel" to="/pbvs_servo/cmd_vel"/>
    <remap from="/stereo/servo_state" to="/pbvs_servo/state"/>
    <remap from="/stereo/estimate" to="/stereo_ga_pose/tool_marker/estimate"/>
    <remap from="/stereo/target_estimate" to="/stereo_ga_pose/marker/estimate"/>
    <remap from="/stereo/ground_truth/pose" to="/ground_truth/tool_pose"/>
    <remap from="/stereo/ground_truth/target_pose" to="/ground_truth/target_pose"/>
  </node>

  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="/stereo"/>
    <arg name="manager" value="/servo_manager"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="models" value="[$(arg tool_model), $(arg target_model)]"/>
    <arg name="tracking" value="true"/>
  </include>

  <node pkg="nodelet" type="nodelet" name="pbvs_servo" args="load stereo_ga_pose/PbvsServoNodelet /servo_manager" output="screen">
    <rosparam command="load" file="$(arg servo_params)"/>
    <param name="mode" value="eye_to_hand"/>
    <param name="desired_relative_pose" value="$(arg desired_relative_pose)"/>
    <param name="start_enabled" value="$(arg start_enabled)"/>
    <remap from="tool_pose" to="/stereo_ga_pose/tool_marker/pose"/>
    <remap from="target_pose" to="/stereo_ga_pose/marker/pose"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find stereo_ga_pose)/config/stereo_ga_pose.rviz"/>
</launch>
