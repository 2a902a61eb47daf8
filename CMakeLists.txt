cmake_minimum_required(VERSION 3.10)
project(stereo_ga_pose)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(SGP_ROS_DEPS roscpp roslib nodelet pluginlib std_msgs sensor_msgs geometry_msgs visualization_msgs diagnostic_msgs
  diagnostic_updater dynamic_reconfigure image_transport cv_bridge message_filters tf2_ros rosbag)
find_package(catkin REQUIRED COMPONENTS ${SGP_ROS_DEPS} message_generation)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(benchmark REQUIRED)

add_message_files(FILES Estimate.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
generate_dynamic_reconfigure_options(cfg/StereoGaPose.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES stereo_ga_pose_core
  CATKIN_DEPENDS ${SGP_ROS_DEPS} message_runtime
  DEPENDS EIGEN3 OpenCV YAML_CPP
)

set(SGP_WARNINGS -Wall -Wextra -Werror)

# The FPGA kernel's C++, compiled for the host as Vitis HLS C simulation does (kernel/README.md).
add_library(stereo_ga_pose_kernel_csim STATIC kernel/sgp_fitness_hls.cpp)
target_include_directories(stereo_ga_pose_kernel_csim PUBLIC kernel PRIVATE kernel/host)
target_compile_options(stereo_ga_pose_kernel_csim PRIVATE ${SGP_WARNINGS} -Wno-unknown-pragmas -Wno-unused-label)
set_property(TARGET stereo_ga_pose_kernel_csim PROPERTY POSITION_INDEPENDENT_CODE ON)

# The method: no ROS header may be included here (see DESIGN.md).
add_library(stereo_ga_pose_core
  src/backends/cpu_fast.cpp
  src/backends/cpu_fast_simd.cpp
  src/backends/cpu_reference.cpp
  src/backends/device_backends.cpp
  src/backends/device_buffers.cpp
  src/backends/hls_csim.cpp
  src/backends/opencl_backend.cpp
  src/backends/xrt_backend.cpp
  src/core/color.cpp
  src/core/evaluation.cpp
  src/core/fitness_backend.cpp
  src/core/genetic_search.cpp
  src/core/label_image.cpp
  src/core/label_simd.cpp
  src/core/object_model.cpp
  src/core/pose.cpp
  src/core/pose_estimator.cpp
  src/core/refinement.cpp
  src/core/simd_level.cpp
  src/core/stereo_rig.cpp
  src/core/thread_pool.cpp
  src/core/yaml_util.cpp
)
target_include_directories(stereo_ga_pose_core PUBLIC include)
target_include_directories(stereo_ga_pose_core SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
find_package(Threads REQUIRED)
find_package(OpenCL REQUIRED)
# Debian's libxrt-dev has no CMake config and a broken xrt.pc: headers under /usr/include/xrt, link by name.
find_path(XRT_INCLUDE_DIR xrt/xrt_device.h PATHS /usr/include/xrt /opt/xilinx/xrt/include REQUIRED)
find_library(XRT_COREUTIL_LIBRARY xrt_coreutil PATHS /opt/xilinx/xrt/lib REQUIRED)
target_include_directories(stereo_ga_pose_core SYSTEM PRIVATE ${XRT_INCLUDE_DIR})
target_compile_definitions(stereo_ga_pose_core PRIVATE SGP_KERNEL_DIR="${PROJECT_SOURCE_DIR}/kernel")
target_link_libraries(stereo_ga_pose_core PUBLIC ${OpenCV_LIBS} yaml-cpp Threads::Threads
  PRIVATE stereo_ga_pose_kernel_csim OpenCL::OpenCL ${XRT_COREUTIL_LIBRARY} uuid)
# No fused multiply-add anywhere in the core: every backend (scalar, SIMD, kernel C-sim, device) repeats the
# same double operations in the same order, which is what makes their counts bit-identical on any target.
target_compile_options(stereo_ga_pose_core PRIVATE ${SGP_WARNINGS} -ffp-contract=off)
target_compile_options(stereo_ga_pose_kernel_csim PRIVATE -ffp-contract=off)

add_library(stereo_ga_pose_render src/render/accuracy.cpp src/render/stereo_renderer.cpp)
target_link_libraries(stereo_ga_pose_render PUBLIC stereo_ga_pose_core)
target_compile_options(stereo_ga_pose_render PRIVATE ${SGP_WARNINGS})

add_library(stereo_ga_pose_tools_common src/tools/common.cpp)
target_link_libraries(stereo_ga_pose_tools_common PUBLIC stereo_ga_pose_render nlohmann_json::nlohmann_json)
target_compile_options(stereo_ga_pose_tools_common PRIVATE ${SGP_WARNINGS})
target_compile_definitions(stereo_ga_pose_tools_common PRIVATE SGP_DEFAULT_MODEL="${PROJECT_SOURCE_DIR}/config/model_4ball.yaml")

foreach(tool accuracy estimate render)
  add_executable(${tool} src/tools/${tool}.cpp)
  target_link_libraries(${tool} stereo_ga_pose_tools_common CLI11::CLI11)
  target_compile_options(${tool} PRIVATE ${SGP_WARNINGS})
endforeach()

add_executable(bench src/tools/bench.cpp)
target_link_libraries(bench stereo_ga_pose_tools_common benchmark::benchmark)
target_compile_options(bench PRIVATE ${SGP_WARNINGS})

# The ROS shells: nodelet, standalone node, compressed transport, sample bag writer.
add_library(stereo_ga_pose_nodelet src/ros/conversions.cpp src/ros/stereo_ga_pose_nodelet.cpp)
target_include_directories(stereo_ga_pose_nodelet SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(stereo_ga_pose_nodelet stereo_ga_pose_render ${catkin_LIBRARIES})
add_dependencies(stereo_ga_pose_nodelet ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
target_compile_options(stereo_ga_pose_nodelet PRIVATE ${SGP_WARNINGS})

add_library(stereo_ga_pose_transport src/ros/compressed_subscriber.cpp)
target_include_directories(stereo_ga_pose_transport SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(stereo_ga_pose_transport ${catkin_LIBRARIES} ${OpenCV_LIBS})
target_compile_options(stereo_ga_pose_transport PRIVATE ${SGP_WARNINGS})

add_executable(stereo_ga_pose_node src/ros/stereo_ga_pose_node.cpp)
target_include_directories(stereo_ga_pose_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(stereo_ga_pose_node ${catkin_LIBRARIES})
target_compile_options(stereo_ga_pose_node PRIVATE ${SGP_WARNINGS})

add_executable(make_sample_bag src/ros/make_sample_bag.cpp)
target_include_directories(make_sample_bag SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(make_sample_bag stereo_ga_pose_nodelet CLI11::CLI11)
target_compile_definitions(make_sample_bag PRIVATE SGP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(make_sample_bag PRIVATE ${SGP_WARNINGS})

install(TARGETS stereo_ga_pose_nodelet stereo_ga_pose_transport
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
add_executable(pose_evaluator src/ros/pose_evaluator.cpp)
target_include_directories(pose_evaluator PRIVATE include)
target_include_directories(pose_evaluator SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(pose_evaluator ${catkin_LIBRARIES})
add_dependencies(pose_evaluator ${PROJECT_NAME}_generate_messages_cpp)
target_compile_options(pose_evaluator PRIVATE ${SGP_WARNINGS})

add_executable(node_bench src/ros/node_bench.cpp)
target_include_directories(node_bench SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(node_bench stereo_ga_pose_nodelet ${catkin_LIBRARIES})
target_compile_options(node_bench PRIVATE ${SGP_WARNINGS})

install(TARGETS make_sample_bag node_bench pose_evaluator stereo_ga_pose_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml transport_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch rosbag DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

install(TARGETS stereo_ga_pose_core stereo_ga_pose_kernel_csim stereo_ga_pose_render stereo_ga_pose_tools_common
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS accuracy bench estimate render RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_core
    test/test_color.cpp
    test/test_devices.cpp
    test/test_fitness.cpp
    test/test_genetic_search.cpp
    test/test_model.cpp
    test/test_params.cpp
    test/test_pose_recovery.cpp
    test/test_stereo_rig.cpp
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_core stereo_ga_pose_render gtest_main)
  target_compile_definitions(test_core PRIVATE SGP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(test_core PRIVATE ${SGP_WARNINGS})

  catkin_add_gtest(test_cli test/test_cli.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_cli stereo_ga_pose_tools_common gtest_main)
  target_compile_definitions(test_cli PRIVATE SGP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SGP_ESTIMATE_BIN="$<TARGET_FILE:estimate>" SGP_RENDER_BIN="$<TARGET_FILE:render>"
    SGP_BENCH_BIN="$<TARGET_FILE:bench>")
  add_dependencies(test_cli estimate render bench)

  find_package(rostest REQUIRED)
  foreach(t replay interface bad_input)
    add_rostest_gtest(test_${t} test/${t}.test test/test_${t}.cpp)
    target_include_directories(test_${t} PRIVATE include)
    target_include_directories(test_${t} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(test_${t} stereo_ga_pose_nodelet ${catkin_LIBRARIES} gtest)
    add_dependencies(test_${t} ${PROJECT_NAME}_generate_messages_cpp stereo_ga_pose_nodelet stereo_ga_pose_node
      stereo_ga_pose_transport)
    target_compile_options(test_${t} PRIVATE ${SGP_WARNINGS})
  endforeach()
  target_compile_options(test_cli PRIVATE ${SGP_WARNINGS})
endif()
