<?xml version="1.0"?>
<package format="3">
  <name>stereo_ga_pose</name>
  <version>0.7.0</version>
  <description>
    6-DoF pose of a known coloured object (default: a four-ball marker) from a synchronized stereo
    pair, by model-based matching (hue tests on evaluation points) searched with a genetic algorithm,
    published as PoseStamped, PoseWithCovarianceStamped and tf for visual servoing. A ROS-free core
    with pluggable fitness backends: the CPU (SIMD), OpenCL, and an FPGA kernel through XRT, falling
    back to the CPU when no device is usable.
  </description>
  <maintainer email="dev@stereo-ga-pose.invalid">stereo_ga_pose developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>image_transport</depend>
  <depend>cv_bridge</depend>
  <depend>message_filters</depend>
  <depend>tf2_ros</depend>
  <depend>rosbag</depend>
  <depend>rosgraph_msgs</depend>
  <!-- The PBVS servo and the closed-loop simulator (ViSP 3.5: Debian's libvisp-vs-dev, libvisp-robot-dev);
       SGP_WITH_VISP=OFF builds without them. -->
  <depend condition="$SGP_WITH_VISP != OFF">visp</depend>
  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>yaml-cpp</depend>
  <build_depend>nlohmann-json-dev</build_depend>
  <!-- Optional: the OpenCL and XRT backends are built when these are found (SGP_WITH_OPENCL, SGP_WITH_XRT);
       SGP_WITH_OPENCL=OFF or SGP_WITH_XRT=OFF in the environment leaves them out of rosdep's list too. -->
  <depend condition="$SGP_WITH_OPENCL != OFF">ocl-icd-opencl-dev</depend>
  <depend condition="$SGP_WITH_XRT != OFF">libxrt-dev</depend>
  <build_depend>cli11</build_depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <!-- rviz is optional (the launch files' rviz:=true): not a dependency, so headless robots do not pull it in. -->
  <exec_depend>image_proc</exec_depend>  <!-- launch/stereo_image_proc_pipeline.launch -->
  <test_depend>stereo_image_proc</test_depend>
  <build_depend>benchmark</build_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
    <image_transport plugin="${prefix}/transport_plugins.xml"/>
  </export>
</package>
