<!-- stereo_ga_pose straight on the driver's raw images (left/ and right/ image_raw + camera_info with the full
     K, D, R, P): each camera projects the model through its own K and D; no rectification pass. With
     extrinsics:=tf the right camera's pose comes from tf at each image stamp (verging or pan-tilt heads). -->
<launch>
  <arg name="camera" default="stereo" doc="namespace holding left/ and right/ image_raw + camera_info"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml"/>
  <arg name="left" default="$(arg camera)/left" doc="left camera namespace"/>
  <arg name="right" default="$(arg camera)/right" doc="right camera namespace"/>
  <arg name="model" default="" doc="object model YAML (~model); empty: the params file's"/>
  <arg name="name" default="stereo_ga_pose" doc="the estimator's node name"/>
  <arg name="colors_file" default="" doc="~colors_file; empty: the params file's"/>
  <arg name="expected_rate" default="" doc="the camera's frame rate for diagnostics (~expected_rate); empty: the params file's"/>
  <arg name="extrinsics" default="camera_info" doc="camera_info (the stereo calibration's R, P) or tf"/>
  <arg name="image_transport" default="" doc="raw, compressed or sgp_compressed; empty: the params file's"/>
  <arg name="backend" default="" doc="fitness backend; empty: the params file's (raw input runs on the cpu)"/>
  <arg name="manager" default=""/>
  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="left" value="$(arg left)"/>
    <arg name="right" value="$(arg right)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="name" value="$(arg name)"/>
    <arg name="colors_file" value="$(arg colors_file)"/>
    <arg name="expected_rate" value="$(arg expected_rate)"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="input" value="raw"/>
    <arg name="extrinsics" value="$(arg extrinsics)"/>
    <arg name="image_transport" value="$(arg image_transport)"/>
    <arg name="backend" value="$(arg backend)"/>
    <arg name="manager" value="$(arg manager)"/>
  </include>
</launch>
