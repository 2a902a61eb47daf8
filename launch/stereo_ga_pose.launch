<!-- Runs the stereo_ga_pose nodelet on a rectified stereo camera.
     Standalone by default; give `manager` to load it into an existing nodelet manager (e.g. stereo_image_proc's). -->
<launch>
  <arg name="camera" default="stereo" doc="namespace holding left/ and right/ image_rect_color + camera_info"/>
  <arg name="left" default="$(arg camera)/left" doc="left camera namespace"/>
  <arg name="right" default="$(arg camera)/right" doc="right camera namespace"/>
  <arg name="model" default="$(find stereo_ga_pose)/config/model_4ball.yaml" doc="object model YAML"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml" doc="parameter YAML (same as estimate --params)"/>
  <arg name="backend" default="cpu" doc="fitness backend"/>
  <arg name="image_transport" default="raw" doc="raw or compressed"/>
  <arg name="approximate_sync" default="false"/>
  <arg name="tracking" default="true" doc="carry the population across frames (video)"/>
  <arg name="manager" default="" doc="existing nodelet manager to load into; empty = standalone"/>
  <arg name="name" default="stereo_ga_pose"/>

  <arg name="nodelet_args" value="standalone stereo_ga_pose/StereoGaPoseNodelet" if="$(eval manager == '')"/>
  <arg name="nodelet_args" value="load stereo_ga_pose/StereoGaPoseNodelet $(arg manager)" unless="$(eval manager == '')"/>

  <node pkg="nodelet" type="nodelet" name="$(arg name)" args="$(arg nodelet_args)" output="screen">
    <rosparam command="load" file="$(arg params)"/>
    <param name="model" value="$(arg model)"/>
    <param name="backend" value="$(arg backend)"/>
    <param name="image_transport" value="$(arg image_transport)"/>
    <param name="approximate_sync" value="$(arg approximate_sync)"/>
    <param name="tracking/enabled" value="$(arg tracking)"/>
    <remap from="left/image_rect_color" to="$(arg left)/image_rect_color"/>
    <remap from="left/camera_info" to="$(arg left)/camera_info"/>
    <remap from="right/image_rect_color" to="$(arg right)/image_rect_color"/>
    <remap from="right/camera_info" to="$(arg right)/camera_info"/>
  </node>
</launch>
