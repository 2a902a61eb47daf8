<!-- stereo_ga_pose straight on the driver's raw images (left/ and right/ image_raw + camera_info with the full
     K, D, R, P): each camera projects the model through its own K and D; no rectification pass. With
     extrinsics:=tf the right camera's pose comes from tf at each image stamp (verging or pan-tilt heads). -->
<launch>
  <arg name="camera" default="stereo" doc="namespace holding left/ and right/ image_raw + camera_info"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml"/>
  <arg name="extrinsics" default="camera_info" doc="camera_info (the stereo calibration's R, P) or tf"/>
  <arg name="image_transport" default="" doc="raw, compressed or sgp_compressed; empty: the params file's"/>
  <arg name="backend" default="" doc="fitness backend; empty: the params file's (raw input runs on the cpu)"/>
  <arg name="manager" default=""/>
  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="$(arg camera)"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="input" value="raw"/>
    <arg name="extrinsics" value="$(arg extrinsics)"/>
    <arg name="image_transport" value="$(arg image_transport)"/>
    <arg name="backend" value="$(arg backend)"/>
    <arg name="manager" value="$(arg manager)"/>
  </include>
</launch>
