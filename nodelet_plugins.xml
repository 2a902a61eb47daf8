<class_libraries>
  <library path="lib/libstereo_ga_pose_nodelet">
    <class name="stereo_ga_pose/StereoGaPoseNodelet" type="stereo_ga_pose::StereoGaPoseNodelet" base_class_type="nodelet::Nodelet">
      <description>Stereo GA pose estimator: synchronized stereo in, PoseStamped, covariance, tf, estimate, markers and diagnostics out.</description>
    </class>
  </library>
  <library path="lib/libstereo_ga_pose_servo_nodelet">
    <class name="stereo_ga_pose/PbvsServoNodelet" type="stereo_ga_pose::PbvsServoNodelet" base_class_type="nodelet::Nodelet">
      <description>Position-based visual servo (ViSP vpServo, eye-in-hand): the marker's pose in, the camera's TwistStamped out; starts disabled.</description>
    </class>
  </library>
  <library path="lib/libstereo_ga_pose_sim_nodelet">
    <class name="stereo_ga_pose/SimStereoCameraNodelet" type="stereo_ga_pose::SimStereoCameraNodelet" base_class_type="nodelet::Nodelet">
      <description>Closed-loop stereo simulator: renders the marker as a moving camera sees it under cmd_vel; ground truth, lockstep /clock.</description>
    </class>
  </library>
  <library path="lib/libstereo_ga_pose_bench_nodelet">
    <class name="stereo_ga_pose/NodeBenchNodelet" type="stereo_ga_pose::NodeBenchNodelet" base_class_type="nodelet::Nodelet">
      <description>node_bench in the estimator's manager: rendered stereo sent by pointer at ~rate; delivered fraction and latency on ~report.</description>
    </class>
  </library>
</class_libraries>
