<!-- The README demo: replays the bundled bag through the nodelet headless and prints a summary. -->
<launch>
  <arg name="rviz" default="false"/>
  <arg name="rate" default="1.0"/>
  <include file="$(find stereo_ga_pose)/launch/replay.launch">
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="wait_for" value="/pose_evaluator"/>
  </include>
  <!-- The player stops the estimator when the bag ends, lets the evaluator print its summary when the poses
       stop, and then ends the launch as Ctrl-C would. -->
  <node pkg="stereo_ga_pose" type="pose_evaluator" name="pose_evaluator" output="screen">
    <remap from="pose" to="/stereo_ga_pose/pose"/>
    <remap from="estimate" to="/stereo_ga_pose/estimate"/>
    <remap from="pose_with_covariance" to="/stereo_ga_pose/pose_with_covariance"/>
  </node>
</launch>
