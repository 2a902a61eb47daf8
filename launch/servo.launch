<!-- On the robot: the estimator behind a stereo driver (the args of stereo_ga_pose.launch) and the PBVS servo,
     in one nodelet manager. The servo starts disabled: it sends nothing until
     `rosservice call /pbvs_servo/enable true`. Its twist (~cmd_vel) is the camera's velocity in its optical frame,
     or rotated into output_frame through tf (e.g. base_link) for an arm's Cartesian velocity controller:
     remap /pbvs_servo/cmd_vel to that controller's command topic. -->
<launch>
  <arg name="camera" default="stereo" doc="namespace holding left/ and right/ image_rect_color (or image_raw) + camera_info"/>
  <arg name="left" default="$(arg camera)/left"/>
  <arg name="right" default="$(arg camera)/right"/>
  <arg name="model" default="" doc="object model YAML; empty: the params file's, else config/model_4ball.yaml"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml" doc="estimator parameters"/>
  <arg name="input" default="" doc="rectified or raw; empty: the params file's"/>
  <arg name="name" default="stereo_ga_pose" doc="the estimator's node name"/>
  <arg name="servo_params" default="$(find stereo_ga_pose)/config/servo.yaml" doc="servo parameters"/>
  <arg name="desired_pose" default="" doc="&quot;x y z qx qy qz qw&quot;, the marker in the camera frame at the goal; empty: servo_params'"/>
  <arg name="output_frame" default="" doc="frame of ~cmd_vel; empty: servo_params' (default: the camera's optical frame)"/>
  <arg name="cmd_vel" default="/pbvs_servo/cmd_vel" doc="where the twist goes (the robot's velocity command topic)"/>

  <node pkg="nodelet" type="nodelet" name="servo_manager" args="manager" output="screen"/>
  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="left" value="$(arg left)"/>
    <arg name="right" value="$(arg right)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="input" value="$(arg input)"/>
    <arg name="name" value="$(arg name)"/>
    <arg name="tracking" value="true"/>
    <arg name="manager" value="/servo_manager"/>
  </include>
  <node pkg="nodelet" type="nodelet" name="pbvs_servo" args="load stereo_ga_pose/PbvsServoNodelet /servo_manager" output="screen">
    <rosparam command="load" file="$(arg servo_params)"/>
    <param if="$(eval desired_pose != '')" name="desired_pose" value="$(arg desired_pose)"/>
    <param if="$(eval output_frame != '')" name="output_frame" value="$(arg output_frame)"/>
    <param name="start_enabled" value="false"/>
    <remap from="pose" to="$(arg name)/pose"/>
    <remap from="/pbvs_servo/cmd_vel" to="$(arg cmd_vel)"/>
  </node>
</launch>
