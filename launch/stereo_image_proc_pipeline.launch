<!-- The pipeline a user runs: the driver's image_raw -> image_proc debayer + rectify (what stereo_image_proc's
     launch loads per camera, without the disparity it does not need) -> stereo_ga_pose, all in one nodelet
     manager so the images pass by pointer. The pose comes out in the left camera's optical frame. -->
<launch>
  <arg name="camera" default="stereo" doc="namespace holding left/ and right/ image_raw + camera_info"/>
  <arg name="manager" default="stereo_pipeline_manager"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml"/>
  <arg name="left" default="$(arg camera)/left" doc="left camera namespace"/>
  <arg name="right" default="$(arg camera)/right" doc="right camera namespace"/>
  <arg name="model" default="" doc="object model YAML (~model); empty: the params file's"/>
  <arg name="name" default="stereo_ga_pose" doc="the estimator's node name"/>
  <arg name="colors_file" default="" doc="~colors_file; empty: the params file's"/>
  <arg name="expected_rate" default="" doc="the camera's frame rate for diagnostics (~expected_rate); empty: the params file's"/>
  <arg name="backend" default="" doc="fitness backend; empty: the params file's"/>
  <arg name="raw_transport" default="raw" doc="how image_proc reads image_raw: raw, compressed or sgp_compressed (JPEG bags)"/>
  <arg name="approximate_sync" default="" doc="true/false; empty: the params file's"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <group ns="$(arg left)">
    <node pkg="nodelet" type="nodelet" name="debayer" args="load image_proc/debayer /$(arg manager) --no-bond">
      <param name="image_transport" value="$(arg raw_transport)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="rectify_color" args="load image_proc/rectify /$(arg manager) --no-bond">
      <remap from="image_mono" to="image_color"/>
      <remap from="image_rect" to="image_rect_color"/>
    </node>
  </group>
  <group ns="$(arg right)">
    <node pkg="nodelet" type="nodelet" name="debayer" args="load image_proc/debayer /$(arg manager) --no-bond">
      <param name="image_transport" value="$(arg raw_transport)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="rectify_color" args="load image_proc/rectify /$(arg manager) --no-bond">
      <remap from="image_mono" to="image_color"/>
      <remap from="image_rect" to="image_rect_color"/>
    </node>
  </group>
  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="left" value="$(arg left)"/>
    <arg name="right" value="$(arg right)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="name" value="$(arg name)"/>
    <arg name="colors_file" value="$(arg colors_file)"/>
    <arg name="expected_rate" value="$(arg expected_rate)"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="backend" value="$(arg backend)"/>
    <arg name="input" value="rectified"/>
    <arg name="image_transport" value="raw"/>
    <arg name="approximate_sync" value="$(arg approximate_sync)"/>
    <arg name="manager" value="/$(arg manager)"/>
  </include>
</launch>
