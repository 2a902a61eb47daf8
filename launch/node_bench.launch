<!-- The node end to end under load: the estimator on /bench, fed rendered 640x480 stereo at `rate` with tracking
     on, and the delivered fraction and latency printed when done (then everything exits).
     in_manager true: the load comes from stereo_ga_pose/NodeBenchNodelet in the estimator's own nodelet
     manager, frames by pointer (no serialization, no copy), as behind stereo_image_proc in one manager.
     in_manager false: from the node_bench process, over TCP, as from a camera driver in its own process. -->
<launch>
  <arg name="rate" default="300" doc="frames per second sent"/>
  <arg name="duration" default="8" doc="seconds measured, after one second of warm-up"/>
  <arg name="in_manager" default="true" doc="true: the bench nodelet in the estimator's manager; false: a separate node_bench process"/>
  <arg name="workers" default="2" doc="the manager's worker threads (in_manager)"/>
  <arg name="params" default="$(find stereo_ga_pose)/config/stereo_ga_pose.yaml" doc="the estimator's parameter YAML"/>
  <arg name="report_file" default="" doc="also write the report (YAML) here"/>

  <node if="$(arg in_manager)" pkg="nodelet" type="nodelet" name="bench_manager" args="manager" output="screen" required="true">
    <param name="num_worker_threads" value="$(arg workers)"/>
  </node>
  <include file="$(find stereo_ga_pose)/launch/stereo_ga_pose.launch">
    <arg name="camera" value="/bench"/>
    <arg name="params" value="$(arg params)"/>
    <arg name="expected_rate" value="$(arg rate)"/>
    <arg name="manager" value="$(eval 'bench_manager' if in_manager else '')"/>
  </include>
  <node if="$(arg in_manager)" pkg="nodelet" type="nodelet" name="node_bench"
        args="load stereo_ga_pose/NodeBenchNodelet bench_manager" output="screen">
    <param name="rate" value="$(arg rate)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="report_file" value="$(arg report_file)"/>
    <param name="shutdown_when_done" value="true"/>
  </node>
  <node unless="$(arg in_manager)" pkg="stereo_ga_pose" type="node_bench" name="node_bench" output="screen" required="true">
    <param name="rate" value="$(arg rate)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="report_file" value="$(arg report_file)"/>
  </node>
</launch>
