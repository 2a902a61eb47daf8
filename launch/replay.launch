<!-- Replays a stereo bag (default: the bundled sample) through stereo_ga_pose with simulated time; optional rviz. -->
<launch>
  <arg name="bag" default="$(find stereo_ga_pose)/rosbag/sample.bag"/>
  <arg name="rate" default="1.0" doc="playback rate"/>
  <arg name="rviz" default="false"/>
  <arg name="loop" default="false" doc="replay the bag again and again (for watching in rviz)"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml"/>
  <arg name="backend" default="" doc="fitness backend; empty: the params file's"/>

  <param name="use_sim_time" value="true"/>
  <arg name="player_required" default="true" doc="end the launch when the bag ends"/>
  <arg name="delay" default="1" doc="seconds before playback starts (subscribers connect)"/>
  <node unless="$(arg loop)" pkg="rosbag" type="play" name="player" required="$(arg player_required)"
        args="--clock --quiet -d $(arg delay) -r $(arg rate) $(arg bag)"/>
  <node if="$(arg loop)" pkg="rosbag" type="play" name="player" args="--clock --quiet -l -d $(arg delay) -r $(arg rate) $(arg bag)"/>
  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="stereo"/>
    <arg name="image_transport" value="compressed"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="backend" value="$(arg backend)"/>
  </include>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find stereo_ga_pose)/config/stereo_ga_pose.rviz"/>
</launch>
