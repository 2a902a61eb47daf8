<!-- The servo demo of scripts/demo.sh (its servo mode): the simulated closed loop (servo_sim.launch) with the
     servo enabled at start-up, recorded for `duration` simulated seconds into `bag`; the launch ends when the
     recording does. -->
<launch>
  <arg name="bag" doc="bag file to write"/>
  <arg name="duration" default="10" doc="simulated seconds to record"/>
  <arg name="start_pose" default="0.092 -0.065 0.7 0.09446 0.18892 0.04723 0.97630"/>
  <include file="$(find stereo_ga_pose)/launch/servo_sim.launch">
    <arg name="start_enabled" value="true"/>
    <arg name="start_pose" value="$(arg start_pose)"/>
  </include>
  <node pkg="rosbag" type="record" name="servo_recorder" required="true"
        args="-O $(arg bag) --duration=$(arg duration) /pbvs_servo/state /pbvs_servo/cmd_vel /ground_truth/pose /stereo_ga_pose/pose"/>
</launch>
