<!-- Replays a stereo bag (default: the bundled sample) through stereo_ga_pose with simulated time; optional rviz. -->
<launch>
  <arg name="bag" default="$(find stereo_ga_pose)/rosbag/sample.bag"/>
  <arg name="rate" default="1.0" doc="playback rate"/>
  <arg name="rviz" default="false"/>
  <arg name="loop" default="false" doc="replay the bag again and again (for watching in rviz)"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml"/>
  <arg name="backend" default="" doc="fitness backend; empty: the params file's"/>

  <param name="use_sim_time" value="true"/>
  <arg name="stop_at_end" default="true" doc="when the bag ends, stop the estimator too, so the launch ends (cleanly)"/>
  <arg name="delay" default="1" doc="seconds before playback starts (subscribers connect)"/>
  <arg name="wait_for" default="" doc="with stop_at_end: a node to let finish before the launch ends (e.g. an evaluator)"/>
  <arg name="player_end" value="--stop /stereo_ga_pose --end-launch" if="$(arg stop_at_end)"/>
  <arg name="player_end" value="" unless="$(arg stop_at_end)"/>
  <arg name="player_wait" value="--wait $(arg wait_for)" if="$(eval wait_for != '')"/>
  <arg name="player_wait" value="" unless="$(eval wait_for != '')"/>
  <node unless="$(arg loop)" pkg="stereo_ga_pose" type="replay_player.py" name="player"
        args="$(arg player_end) $(arg player_wait) -- --clock --quiet -d $(arg delay) -r $(arg rate) $(arg bag)"/>
  <node if="$(arg loop)" pkg="rosbag" type="play" name="player" args="--clock --quiet -l -d $(arg delay) -r $(arg rate) $(arg bag)"/>
  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="stereo"/>
    <arg name="image_transport" value="compressed"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="backend" value="$(arg backend)"/>
  </include>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find stereo_ga_pose)/config/stereo_ga_pose.rviz"/>
</launch>
