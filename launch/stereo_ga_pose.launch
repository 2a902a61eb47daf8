<!-- Runs the stereo_ga_pose nodelet on a stereo camera: rectified (image_rect_color) or, with input:=raw,
     straight on the driver's image_raw through each camera's K and D.
     Standalone by default; give `manager` to load it into an existing nodelet manager (e.g. stereo_image_proc's).
     Parameters come from `params` (config/stereo_ga_pose.yaml); the args below override it only when given. -->
<launch>
  <arg name="camera" default="stereo" doc="namespace holding left/ and right/ image_rect_color (or image_raw) + camera_info"/>
  <arg name="left" default="$(arg camera)/left" doc="left camera namespace"/>
  <arg name="right" default="$(arg camera)/right" doc="right camera namespace"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml" doc="parameter YAML (same as estimate --params)"/>
  <arg name="model" default="" doc="object model YAML (~model); empty: the params file's, else config/model_4ball.yaml"/>
  <arg name="models" default="" doc="several object models, a YAML list &quot;[a.yaml, b.yaml]&quot; (~models): each model's topics under ~&lt;frame_id&gt;/; empty: the params file's"/>
  <arg name="backend" default="" doc="fitness backend (~backend); empty: the params file's"/>
  <arg name="image_transport" default="" doc="raw or compressed (~image_transport); empty: the params file's"/>
  <arg name="approximate_sync" default="" doc="true/false (~approximate_sync); empty: the params file's"/>
  <arg name="input" default="" doc="rectified or raw (~input); empty: the params file's"/>
  <arg name="extrinsics" default="" doc="camera_info or tf (~extrinsics, input raw); empty: the params file's"/>
  <arg name="tracking" default="" doc="true/false (~tracking/enabled); empty: the params file's"/>
  <arg name="expected_rate" default="" doc="the camera's frame rate in Hz, which diagnostics hold the processed rate to (~expected_rate); empty: the params file's"/>
  <arg name="colors_file" default="" doc="where the colour services save the colours, loaded at start when present (~colors_file); empty: the params file's"/>
  <arg name="manager" default="" doc="existing nodelet manager to load into; empty = standalone"/>
  <arg name="name" default="stereo_ga_pose"/>
  <arg name="respawn" default="false" doc="restart the nodelet when it dies (it keeps its tuned parameters)"/>

  <arg name="nodelet_args" value="standalone stereo_ga_pose/StereoGaPoseNodelet" if="$(eval manager == '')"/>
  <arg name="nodelet_args" value="load stereo_ga_pose/StereoGaPoseNodelet $(arg manager)" unless="$(eval manager == '')"/>

  <node pkg="nodelet" type="nodelet" name="$(arg name)" args="$(arg nodelet_args)" output="screen" respawn="$(arg respawn)">
    <rosparam command="load" file="$(arg params)"/>
    <param if="$(eval model != '')" name="model" value="$(arg model)"/>
    <rosparam if="$(eval models != '')" param="models" subst_value="true">$(arg models)</rosparam>
    <param if="$(eval backend != '')" name="backend" value="$(arg backend)"/>
    <param if="$(eval image_transport != '')" name="image_transport" value="$(arg image_transport)"/>
    <param if="$(eval approximate_sync != '')" name="approximate_sync" value="$(arg approximate_sync)"/>
    <param if="$(eval tracking != '')" name="tracking/enabled" value="$(arg tracking)"/>
    <param if="$(eval colors_file != '')" name="colors_file" value="$(arg colors_file)"/>
    <param if="$(eval expected_rate != '')" name="expected_rate" value="$(arg expected_rate)"/>
    <param if="$(eval input != '')" name="input" value="$(arg input)"/>
    <param if="$(eval extrinsics != '')" name="extrinsics" value="$(arg extrinsics)"/>
    <remap from="left/image_rect_color" to="$(arg left)/image_rect_color"/>
    <remap from="left/camera_info" to="$(arg left)/camera_info"/>
    <remap from="right/image_rect_color" to="$(arg right)/image_rect_color"/>
    <remap from="right/camera_info" to="$(arg right)/camera_info"/>
    <remap from="left/image_raw" to="$(arg left)/image_raw"/>
    <remap from="right/image_raw" to="$(arg right)/image_raw"/>
  </node>
</launch>
