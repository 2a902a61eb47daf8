<library path="lib/libstereo_ga_pose_transport">
  <class name="image_transport/sgp_compressed_sub" type="stereo_ga_pose::CompressedSubscriber" base_class_type="image_transport::SubscriberPlugin">
    <description>Decodes JPEG/PNG sensor_msgs/CompressedImage on the standard /compressed topic (Debian ships no compressed_image_transport); transport name sgp_compressed.</description>
  </class>
</library>
