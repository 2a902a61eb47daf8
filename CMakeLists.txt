cmake_minimum_required(VERSION 3.10)
project(stereo_ga_pose)
# The other executables under scripts/ (demo, tests, fuzzing, device and arm64 checks) run from a source checkout
# against its workspace, never from an install: not installed on purpose.
#catkin_lint: ignore uninstalled_script

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# SGP_WITH_ROS=OFF builds what needs no ROS: the core, the backends, the CLI tools, the bench and the gtests, with
# plain CMake (the arm64 cross build, cmake/aarch64-linux-gnu.cmake, and anyone without catkin). Its build folder
# has the devel space's layout (lib/, lib/stereo_ga_pose/, share/stereo_ga_pose), so the tools find their data.
option(SGP_WITH_ROS "build the ROS nodelet, node, messages and rostests (needs catkin)" ON)
set(SGP_ROS_DEPS roscpp roslib nodelet pluginlib std_msgs std_srvs sensor_msgs geometry_msgs visualization_msgs diagnostic_msgs
  diagnostic_updater dynamic_reconfigure image_transport cv_bridge message_filters tf2_ros rosbag rosgraph_msgs)
if(SGP_WITH_ROS)
  find_package(catkin REQUIRED COMPONENTS ${SGP_ROS_DEPS} message_generation)
endif()
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(benchmark REQUIRED)

if(SGP_WITH_ROS)
  add_message_files(FILES Estimate.msg ServoState.msg)
  add_service_files(FILES SetColor.srv)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs)
  generate_dynamic_reconfigure_options(cfg/StereoGaPose.cfg cfg/Servo.cfg)
endif()

# Optional device backends: ON when the dependency is found; a build without them is a normal build.
find_package(OpenCL QUIET)
find_path(XRT_INCLUDE_DIR xrt/xrt_device.h PATHS /usr/include/xrt /opt/xilinx/xrt/include)
find_library(XRT_COREUTIL_LIBRARY xrt_coreutil PATHS /opt/xilinx/xrt/lib)
set(_sgp_have_xrt OFF)
if(XRT_INCLUDE_DIR AND XRT_COREUTIL_LIBRARY)
  set(_sgp_have_xrt ON)
endif()
option(SGP_WITH_OPENCL "build the OpenCL fitness backend" ${OpenCL_FOUND})
option(SGP_WITH_XRT "build the XRT (FPGA) fitness backend" ${_sgp_have_xrt})
if(SGP_WITH_OPENCL AND NOT OpenCL_FOUND)
  message(FATAL_ERROR "SGP_WITH_OPENCL=ON but OpenCL was not found: apt-get install ocl-icd-opencl-dev opencl-headers, or -DSGP_WITH_OPENCL=OFF")
endif()
if(SGP_WITH_XRT AND NOT _sgp_have_xrt)
  message(FATAL_ERROR "SGP_WITH_XRT=ON but XRT was not found (xrt/xrt_device.h, libxrt_coreutil): apt-get install libxrt-dev, or -DSGP_WITH_XRT=OFF")
endif()
message(STATUS "stereo_ga_pose: OpenCL backend ${SGP_WITH_OPENCL}, XRT backend ${SGP_WITH_XRT} (`estimate --list-backends` says why at run time)")

# The servo's control law and the closed-loop simulator's stepping need ViSP (Debian: libvisp-vs-dev,
# libvisp-robot-dev). Debian ships ViSP's CMake config only in the meta package libvisp-dev, so the four
# libraries are found by name. A build without ViSP is a normal build without the servo.
find_path(VISP_INCLUDE_DIR visp3/vs/vpServo.h)
set(_sgp_visp_libs)
set(_sgp_have_visp ON)
foreach(m vs robot visual_features core)
  find_library(VISP_${m}_LIBRARY visp_${m})
  if(VISP_${m}_LIBRARY)
    list(APPEND _sgp_visp_libs ${VISP_${m}_LIBRARY})
  else()
    set(_sgp_have_visp OFF)
  endif()
endforeach()
if(NOT VISP_INCLUDE_DIR)
  set(_sgp_have_visp OFF)
endif()
option(SGP_WITH_VISP "build the PBVS servo and the closed-loop simulator (ViSP)" ${_sgp_have_visp})
if(SGP_WITH_VISP AND NOT _sgp_have_visp)
  message(FATAL_ERROR "SGP_WITH_VISP=ON but ViSP was not found: apt-get install libvisp-vs-dev libvisp-robot-dev, or -DSGP_WITH_VISP=OFF")
endif()
message(STATUS "stereo_ga_pose: PBVS servo (ViSP) ${SGP_WITH_VISP}")
set(SGP_SERVO_EXPORTS)
if(SGP_WITH_VISP)
  set(SGP_SERVO_EXPORTS stereo_ga_pose_control)
endif()

set(SGP_BACKEND_LIBRARIES stereo_ga_pose_backend_cpu stereo_ga_pose_backend_hls_csim)
if(SGP_WITH_OPENCL)
  list(APPEND SGP_BACKEND_LIBRARIES stereo_ga_pose_backend_opencl)
endif()
if(SGP_WITH_XRT)
  list(APPEND SGP_BACKEND_LIBRARIES stereo_ga_pose_backend_xrt)
endif()

if(SGP_WITH_ROS)
  catkin_package(
    INCLUDE_DIRS include
    LIBRARIES stereo_ga_pose_core stereo_ga_pose_backends ${SGP_BACKEND_LIBRARIES} ${SGP_SERVO_EXPORTS}
    CATKIN_DEPENDS ${SGP_ROS_DEPS} message_runtime
    DEPENDS EIGEN3 OpenCV YAML_CPP
  )
  set(SGP_DEVEL_PREFIX ${CATKIN_DEVEL_PREFIX})
  set(SGP_SHARE_DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  set(SGP_LIB_DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  set(SGP_BIN_DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  set(SGP_GLOBAL_BIN_DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
  set(SGP_INCLUDE_DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
else()
  # The devel space's layout in the build folder, and the install space's destinations, without catkin.
  set(BUILD_SHARED_LIBS ON)
  set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
  set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/${PROJECT_NAME})
  set(SGP_DEVEL_PREFIX ${CMAKE_BINARY_DIR})
  set(SGP_SHARE_DESTINATION share/${PROJECT_NAME})
  set(SGP_LIB_DESTINATION lib)
  set(SGP_BIN_DESTINATION lib/${PROJECT_NAME})
  set(SGP_GLOBAL_BIN_DESTINATION bin)
  set(SGP_INCLUDE_DESTINATION include/${PROJECT_NAME})
  set(CMAKE_INSTALL_RPATH "$ORIGIN;$ORIGIN/..")
  find_package(GTest REQUIRED)
  enable_testing()
  message(STATUS "stereo_ga_pose: SGP_WITH_ROS=OFF: the core, backends, tools, bench and gtests only (no nodelet)")
endif()

# A gtest: catkin's in a ROS build, a plain CTest one otherwise (run under CMAKE_CROSSCOMPILING_EMULATOR when
# cross-compiling).
function(sgp_add_gtest name)
  if(SGP_WITH_ROS)
    catkin_add_gtest(${name} ${ARGN} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} gtest_main)
  else()
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} GTest::gtest_main)
    add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
endfunction()

set(SGP_WARNINGS -Wall -Wextra -Werror)
find_package(Threads REQUIRED)

# The data files (model, kernels) are found at run time in share/stereo_ga_pose beside the library
# (core/data_paths.h). The devel space gets links to the source folders, the install space copies.
file(MAKE_DIRECTORY ${SGP_DEVEL_PREFIX}/${SGP_SHARE_DESTINATION})
foreach(dir config kernel rosbag)
  execute_process(COMMAND ${CMAKE_COMMAND} -E create_symlink ${PROJECT_SOURCE_DIR}/${dir}
    ${SGP_DEVEL_PREFIX}/${SGP_SHARE_DESTINATION}/${dir})
endforeach()
# The scene script beside the tools that run it (render/independent_scenes.h), as the install puts it.
file(MAKE_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
execute_process(COMMAND ${CMAKE_COMMAND} -E create_symlink ${PROJECT_SOURCE_DIR}/scripts/povray_scenes.py
  ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/povray_scenes.py)

# The method: Eigen, OpenCV core/imgproc and yaml-cpp only; no ROS, backend or device header (docs/architecture.md).
add_library(stereo_ga_pose_core
  src/core/color.cpp
  src/core/color_calibration.cpp
  src/core/cpu_reference.cpp
  src/core/data_paths.cpp
  src/core/estimator_params.cpp
  src/core/evaluation.cpp
  src/core/genetic_search.cpp
  src/core/label_image.cpp
  src/core/label_simd.cpp
  src/core/object_model.cpp
  src/core/param_schema.cpp
  src/core/pose.cpp
  src/core/multi_pose_estimator.cpp
  src/core/pose_estimator.cpp
  src/core/blob_seeds.cpp
  src/core/color_adaptation.cpp
  src/core/blob.cpp
  src/core/colour_pieces.cpp
  src/core/outline.cpp
  src/core/edges.cpp
  src/core/pose_fit.cpp
  src/core/sphere_measurement.cpp
  src/core/search_strategy.cpp
  src/core/simd_level.cpp
  src/core/camera_calibration.cpp
  src/core/distortion.cpp
  src/core/stereo_rig.cpp
  src/core/tracking_roi.cpp
  src/core/uncertainty.cpp
  src/core/yaml_util.cpp
)
target_include_directories(stereo_ga_pose_core PUBLIC include PRIVATE kernel)
# Eigen and OpenCV reach the core's users through their imported targets (include paths as SYSTEM).
target_link_libraries(stereo_ga_pose_core PUBLIC Eigen3::Eigen opencv_core opencv_imgproc yaml-cpp PRIVATE ${CMAKE_DL_LIBS})
# No fused multiply-add anywhere in the core or a backend: every backend (scalar, SIMD, kernel C-sim, device)
# repeats the same double operations in the same order, which is what makes their counts bit-identical.
target_compile_options(stereo_ga_pose_core PRIVATE ${SGP_WARNINGS} -ffp-contract=off)

# Backends, one library each; the registry is the only code that names them.
add_library(stereo_ga_pose_backend_cpu src/backends/cpu_fast.cpp src/backends/cpu_fast_avx2.cpp
  src/backends/cpu_fast_avx512.cpp src/backends/cpu_fast_neon.cpp src/backends/thread_pool.cpp)
target_link_libraries(stereo_ga_pose_backend_cpu PUBLIC stereo_ga_pose_core Threads::Threads)

# The FPGA kernel's C++, compiled for the host as Vitis HLS C simulation does (kernel/README.md), and the
# buffer packing every device host shares.
add_library(stereo_ga_pose_kernel_csim STATIC kernel/sgp_fitness_hls.cpp kernel/sgp_ga_hls.cpp)
target_include_directories(stereo_ga_pose_kernel_csim PUBLIC kernel PRIVATE kernel_host)
target_compile_options(stereo_ga_pose_kernel_csim PRIVATE -Wno-unknown-pragmas -Wno-unused-label)
add_library(stereo_ga_pose_device_buffers STATIC src/backends/device_buffers.cpp)
target_include_directories(stereo_ga_pose_device_buffers PRIVATE kernel)
target_link_libraries(stereo_ga_pose_device_buffers PUBLIC stereo_ga_pose_core)
set_property(TARGET stereo_ga_pose_kernel_csim stereo_ga_pose_device_buffers PROPERTY POSITION_INDEPENDENT_CODE ON)

add_library(stereo_ga_pose_backend_hls_csim src/backends/hls_csim.cpp)
target_link_libraries(stereo_ga_pose_backend_hls_csim PUBLIC stereo_ga_pose_core
  PRIVATE stereo_ga_pose_device_buffers stereo_ga_pose_kernel_csim)
set(SGP_ALL_BACKENDS stereo_ga_pose_backend_cpu stereo_ga_pose_backend_hls_csim stereo_ga_pose_kernel_csim
  stereo_ga_pose_device_buffers)

if(SGP_WITH_OPENCL)
  add_library(stereo_ga_pose_backend_opencl src/backends/opencl_backend.cpp)
  target_include_directories(stereo_ga_pose_backend_opencl PRIVATE kernel)
  target_link_libraries(stereo_ga_pose_backend_opencl PUBLIC stereo_ga_pose_core
    PRIVATE stereo_ga_pose_device_buffers stereo_ga_pose_backend_cpu OpenCL::OpenCL)
  list(APPEND SGP_ALL_BACKENDS stereo_ga_pose_backend_opencl)
endif()
if(SGP_WITH_XRT)
  # Debian's libxrt-dev has no CMake config and a broken xrt.pc: headers under /usr/include/xrt, link by name.
  add_library(stereo_ga_pose_backend_xrt src/backends/xrt_backend.cpp)
  target_include_directories(stereo_ga_pose_backend_xrt PRIVATE kernel)
  target_include_directories(stereo_ga_pose_backend_xrt SYSTEM PRIVATE ${XRT_INCLUDE_DIR})
  target_link_libraries(stereo_ga_pose_backend_xrt PUBLIC stereo_ga_pose_core
    PRIVATE stereo_ga_pose_device_buffers stereo_ga_pose_backend_cpu ${XRT_COREUTIL_LIBRARY} uuid)
  list(APPEND SGP_ALL_BACKENDS stereo_ga_pose_backend_xrt)
endif()

add_library(stereo_ga_pose_backends src/backends/registry.cpp)
target_link_libraries(stereo_ga_pose_backends PUBLIC stereo_ga_pose_core PRIVATE ${SGP_BACKEND_LIBRARIES})
target_compile_definitions(stereo_ga_pose_backends PRIVATE $<$<BOOL:${SGP_WITH_OPENCL}>:SGP_HAVE_OPENCL>
  $<$<BOOL:${SGP_WITH_XRT}>:SGP_HAVE_XRT>)
list(APPEND SGP_ALL_BACKENDS stereo_ga_pose_backends)
foreach(t ${SGP_ALL_BACKENDS})
  target_compile_options(${t} PRIVATE ${SGP_WARNINGS} -ffp-contract=off)
endforeach()

add_library(stereo_ga_pose_render src/render/accuracy.cpp src/render/independent_scenes.cpp
  src/render/stereo_renderer.cpp)
target_link_libraries(stereo_ga_pose_render PUBLIC stereo_ga_pose_backends opencv_imgcodecs opencv_calib3d
  PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(stereo_ga_pose_render PRIVATE ${SGP_WARNINGS})

if(SGP_WITH_VISP)
  # control/: pose in, twist out (ROS-free); the simulator's stepping: the renderer moved by that twist.
  add_library(stereo_ga_pose_control src/control/pbvs_controller.cpp)
  target_include_directories(stereo_ga_pose_control SYSTEM PRIVATE ${VISP_INCLUDE_DIR})
  target_link_libraries(stereo_ga_pose_control PUBLIC stereo_ga_pose_core PRIVATE ${_sgp_visp_libs})
  target_compile_options(stereo_ga_pose_control PRIVATE ${SGP_WARNINGS})
  add_library(stereo_ga_pose_sim src/render/servo_simulator.cpp)
  target_link_libraries(stereo_ga_pose_sim PUBLIC stereo_ga_pose_render stereo_ga_pose_control)
  target_compile_options(stereo_ga_pose_sim PRIVATE ${SGP_WARNINGS})
  set(SGP_SERVO_LIBRARIES stereo_ga_pose_control stereo_ga_pose_sim)
endif()

add_library(stereo_ga_pose_tools_common src/tools/common.cpp)
target_link_libraries(stereo_ga_pose_tools_common PUBLIC stereo_ga_pose_render nlohmann_json::nlohmann_json)
target_link_libraries(stereo_ga_pose_tools_common PRIVATE CLI11::CLI11)
target_compile_options(stereo_ga_pose_tools_common PRIVATE ${SGP_WARNINGS})

foreach(tool accuracy calibrate_colors estimate paper_experiment render)
  add_executable(${tool} src/tools/${tool}.cpp)
  target_link_libraries(${tool} stereo_ga_pose_tools_common CLI11::CLI11)
  target_compile_options(${tool} PRIVATE ${SGP_WARNINGS})
endforeach()

add_executable(bench src/tools/bench.cpp src/tools/bench_cases.cpp src/tools/bench_probe.cpp src/tools/bench_summary.cpp)
target_link_libraries(bench stereo_ga_pose_tools_common stereo_ga_pose_backend_cpu benchmark::benchmark)
if(SGP_WITH_VISP)
  target_link_libraries(bench stereo_ga_pose_control)
  target_compile_definitions(bench PRIVATE SGP_HAVE_VISP)
endif()
target_compile_options(bench PRIVATE ${SGP_WARNINGS})

if(SGP_WITH_ROS)
  # The ROS shells: nodelet, standalone node, compressed transport, sample bag writer.
  add_library(stereo_ga_pose_nodelet src/ros/color_services.cpp src/ros/conversions.cpp src/ros/estimate_publisher.cpp
    src/ros/live_parameters.cpp src/ros/node_diagnostics.cpp src/ros/rig_source.cpp src/ros/stereo_ga_pose_nodelet.cpp
    src/ros/stereo_subscription.cpp)
  target_include_directories(stereo_ga_pose_nodelet SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  # The registry and the backends; no renderer (only the tools and the sample-bag writer draw scenes).
  target_link_libraries(stereo_ga_pose_nodelet stereo_ga_pose_backends ${catkin_LIBRARIES})
  add_dependencies(stereo_ga_pose_nodelet ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
  target_compile_options(stereo_ga_pose_nodelet PRIVATE ${SGP_WARNINGS})

  add_library(stereo_ga_pose_transport src/ros/compressed_subscriber.cpp)
  target_include_directories(stereo_ga_pose_transport SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(stereo_ga_pose_transport ${catkin_LIBRARIES} ${OpenCV_LIBS})
  target_compile_options(stereo_ga_pose_transport PRIVATE ${SGP_WARNINGS})

  # One loader per nodelet (src/ros/nodelet_main.cpp): stereo_ga_pose_node, and with ViSP servo_node and
  # sim_stereo_camera.
  add_executable(stereo_ga_pose_node src/ros/nodelet_main.cpp)
  target_compile_definitions(stereo_ga_pose_node PRIVATE SGP_NODE_NAME="stereo_ga_pose"
    SGP_NODELET_CLASS="stereo_ga_pose/StereoGaPoseNodelet")
  set(SGP_NODE_TARGETS stereo_ga_pose_node)
  if(SGP_WITH_VISP)
    add_executable(servo_node src/ros/nodelet_main.cpp)
    target_compile_definitions(servo_node PRIVATE SGP_NODE_NAME="pbvs_servo"
      SGP_NODELET_CLASS="stereo_ga_pose/PbvsServoNodelet")
    add_executable(sim_stereo_camera src/ros/nodelet_main.cpp)
    target_compile_definitions(sim_stereo_camera PRIVATE SGP_NODE_NAME="sim_stereo_camera"
      SGP_NODELET_CLASS="stereo_ga_pose/SimStereoCameraNodelet")
    list(APPEND SGP_NODE_TARGETS servo_node sim_stereo_camera)
  endif()
  foreach(exe ${SGP_NODE_TARGETS})
    target_include_directories(${exe} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(${exe} ${catkin_LIBRARIES})
    target_compile_options(${exe} PRIVATE ${SGP_WARNINGS})
  endforeach()

  if(SGP_WITH_VISP)
    # The servo (no renderer) and the simulator (the renderer, no estimator), one nodelet library each.
    add_library(stereo_ga_pose_servo_nodelet src/ros/pbvs_servo_nodelet.cpp src/ros/servo_parameters.cpp)
    target_include_directories(stereo_ga_pose_servo_nodelet SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(stereo_ga_pose_servo_nodelet stereo_ga_pose_control ${catkin_LIBRARIES})
    add_dependencies(stereo_ga_pose_servo_nodelet ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
    target_compile_options(stereo_ga_pose_servo_nodelet PRIVATE ${SGP_WARNINGS})
    add_library(stereo_ga_pose_sim_nodelet src/ros/sim_stereo_camera_nodelet.cpp src/ros/servo_parameters.cpp
      src/ros/conversions.cpp)
    target_include_directories(stereo_ga_pose_sim_nodelet SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(stereo_ga_pose_sim_nodelet stereo_ga_pose_sim ${catkin_LIBRARIES})
    add_dependencies(stereo_ga_pose_sim_nodelet ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
    target_compile_options(stereo_ga_pose_sim_nodelet PRIVATE ${SGP_WARNINGS})
    install(TARGETS stereo_ga_pose_servo_nodelet stereo_ga_pose_sim_nodelet
      ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
      LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  endif()

  add_executable(make_sample_bag src/ros/make_sample_bag.cpp)
  target_include_directories(make_sample_bag SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(make_sample_bag stereo_ga_pose_nodelet stereo_ga_pose_render CLI11::CLI11)
  target_compile_options(make_sample_bag PRIVATE ${SGP_WARNINGS})

  install(TARGETS stereo_ga_pose_nodelet stereo_ga_pose_transport
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
  add_executable(pose_evaluator src/ros/pose_evaluator.cpp)
  target_include_directories(pose_evaluator PRIVATE include)
  target_include_directories(pose_evaluator SYSTEM PRIVATE ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})
  target_link_libraries(pose_evaluator ${catkin_LIBRARIES})
  add_dependencies(pose_evaluator ${PROJECT_NAME}_generate_messages_cpp)
  target_compile_options(pose_evaluator PRIVATE ${SGP_WARNINGS})

  # The node's load generator: as a process (node_bench) and as a nodelet in the estimator's manager.
  add_library(stereo_ga_pose_bench_nodelet src/ros/bench_driver.cpp src/ros/node_bench_nodelet.cpp src/ros/conversions.cpp)
  target_include_directories(stereo_ga_pose_bench_nodelet SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(stereo_ga_pose_bench_nodelet stereo_ga_pose_render ${catkin_LIBRARIES})
  add_dependencies(stereo_ga_pose_bench_nodelet ${PROJECT_NAME}_generate_messages_cpp)
  target_compile_options(stereo_ga_pose_bench_nodelet PRIVATE ${SGP_WARNINGS})
  add_executable(node_bench src/ros/node_bench.cpp)
  target_include_directories(node_bench SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(node_bench stereo_ga_pose_bench_nodelet ${catkin_LIBRARIES})
  target_compile_options(node_bench PRIVATE ${SGP_WARNINGS})

  install(TARGETS stereo_ga_pose_bench_nodelet
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  install(TARGETS make_sample_bag node_bench pose_evaluator ${SGP_NODE_TARGETS} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(FILES nodelet_plugins.xml transport_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  install(PROGRAMS scripts/plot_servo.py scripts/povray_scenes.py scripts/replay_player.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(DIRECTORY launch rosbag DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
endif()

install(TARGETS stereo_ga_pose_core ${SGP_ALL_BACKENDS} stereo_ga_pose_render stereo_ga_pose_tools_common ${SGP_SERVO_LIBRARIES}
  ARCHIVE DESTINATION ${SGP_LIB_DESTINATION}
  LIBRARY DESTINATION ${SGP_LIB_DESTINATION}
  RUNTIME DESTINATION ${SGP_GLOBAL_BIN_DESTINATION})
install(TARGETS accuracy bench calibrate_colors estimate paper_experiment render RUNTIME DESTINATION ${SGP_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${SGP_INCLUDE_DESTINATION})
install(DIRECTORY config kernel DESTINATION ${SGP_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING OR NOT SGP_WITH_ROS)
  sgp_add_gtest(test_core
    test/test_color.cpp
    test/test_color_calibration.cpp
    test/test_colour_pieces.cpp
    test/test_devices.cpp
    test/test_device_ga.cpp
    test/test_fitness.cpp
    test/test_genetic_search.cpp
    test/test_independent_scenes.cpp
    test/test_model.cpp
    test/test_multi_model.cpp
    test/test_outline.cpp
    test/test_params.cpp
    test/test_pose_recovery.cpp
    test/test_raw_camera.cpp
    test/test_primitives.cpp
    test/test_stereo_rig.cpp)
  target_link_libraries(test_core stereo_ga_pose_render ${SGP_BACKEND_LIBRARIES})
  target_include_directories(test_core PRIVATE kernel src/core)
  target_link_libraries(test_core nlohmann_json::nlohmann_json)
  target_compile_definitions(test_core PRIVATE SGP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SGP_POVRAY_CACHE="${CMAKE_BINARY_DIR}/povray_scenes"
    $<$<BOOL:${SGP_WITH_OPENCL}>:SGP_HAVE_OPENCL> $<$<BOOL:${SGP_WITH_XRT}>:SGP_HAVE_XRT>)
  target_compile_options(test_core PRIVATE ${SGP_WARNINGS})

  if(SGP_WITH_VISP)
    sgp_add_gtest(test_servo test/test_servo.cpp)
    target_link_libraries(test_servo stereo_ga_pose_sim ${_sgp_visp_libs} opencv_imgproc)
    target_include_directories(test_servo SYSTEM PRIVATE ${VISP_INCLUDE_DIR})
    target_compile_definitions(test_servo PRIVATE SGP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(test_servo PRIVATE ${SGP_WARNINGS})
  endif()

  sgp_add_gtest(test_cli test/test_cli.cpp)
  target_link_libraries(test_cli stereo_ga_pose_tools_common)
  target_compile_definitions(test_cli PRIVATE SGP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SGP_ESTIMATE_BIN="$<TARGET_FILE:estimate>" SGP_RENDER_BIN="$<TARGET_FILE:render>"
    SGP_BENCH_BIN="$<TARGET_FILE:bench>" SGP_PAPER_EXPERIMENT_BIN="$<TARGET_FILE:paper_experiment>"
    SGP_CALIBRATE_COLORS_BIN="$<TARGET_FILE:calibrate_colors>" SGP_ACCURACY_BIN="$<TARGET_FILE:accuracy>"
    $<$<BOOL:${SGP_WITH_VISP}>:SGP_HAVE_VISP>)
  add_dependencies(test_cli estimate render bench paper_experiment calibrate_colors accuracy)
  target_compile_options(test_cli PRIVATE ${SGP_WARNINGS})

  if(SGP_WITH_ROS)
    find_package(rostest REQUIRED)
    foreach(t replay interface bad_input restart pipeline extrinsics_tf sim_time)
      add_rostest_gtest(test_${t} test/${t}.test test/test_${t}.cpp)
      target_include_directories(test_${t} PRIVATE include)
      target_include_directories(test_${t} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})
      target_link_libraries(test_${t} stereo_ga_pose_nodelet stereo_ga_pose_render ${catkin_LIBRARIES} gtest)
      add_dependencies(test_${t} ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg stereo_ga_pose_nodelet
        ${SGP_NODE_TARGETS} stereo_ga_pose_transport)
      target_compile_options(test_${t} PRIVATE ${SGP_WARNINGS})
    endforeach()
    add_rostest_gtest(test_node_bench test/node_bench.test test/test_node_bench.cpp)
    target_include_directories(test_node_bench SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(test_node_bench ${catkin_LIBRARIES} yaml-cpp gtest)
    add_dependencies(test_node_bench stereo_ga_pose_bench_nodelet stereo_ga_pose_nodelet)
    target_compile_options(test_node_bench PRIVATE ${SGP_WARNINGS})
    if(SGP_WITH_VISP)
      # The closed servo loops, eye in hand and eye to hand: ROS-only test code (test/ros_service_util.h).
      foreach(loop servo_loop eye_to_hand)
        add_rostest_gtest(test_${loop} test/${loop}.test test/test_${loop}.cpp)
        target_include_directories(test_${loop} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})
        target_link_libraries(test_${loop} ${catkin_LIBRARIES} gtest)
        add_dependencies(test_${loop} ${PROJECT_NAME}_generate_messages_cpp stereo_ga_pose_servo_nodelet
          stereo_ga_pose_sim_nodelet stereo_ga_pose_nodelet)
        target_compile_options(test_${loop} PRIVATE ${SGP_WARNINGS})
      endforeach()
    endif()
    add_rostest(test/raw.test DEPENDENCIES test_pipeline)  # the same checks, raw input straight from the bag
    target_compile_definitions(test_restart PRIVATE SGP_ESTIMATE_BIN="$<TARGET_FILE:estimate>")
    add_dependencies(test_restart estimate)
  endif()
endif()
