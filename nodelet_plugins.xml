<library path="lib/libstereo_ga_pose_nodelet">
  <class name="stereo_ga_pose/StereoGaPoseNodelet" type="stereo_ga_pose::StereoGaPoseNodelet" base_class_type="nodelet::Nodelet">
    <description>Stereo GA pose estimator: synchronized stereo in, PoseStamped, covariance, tf, estimate, markers and diagnostics out.</description>
  </class>
</library>
