#!/usr/bin/env bash
# The install space a robot gets: `catkin_make install` into a temporary prefix, then, in a shell that sources
# only that prefix's setup.bash (no workspace, no source tree on any path), the demo replay must publish poses
# and `estimate --backend opencl` must find its installed kernel. Called by test.sh after the main build.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_deps
ensure_ros_hostname
PREFIX="${SGP_INSTALL_PREFIX:-$WS/install_check}"
rm -rf "$PREFIX"
log="$WS/install.log"
prepare_workspace
echo ">> install space: catkin_make install into $PREFIX" >&2
# In a clean environment: a sourced devel space would be recorded as the install space's parent workspace, and
# the install space would then reach back into the source tree.
env -i HOME="$HOME" PATH=/usr/bin:/bin bash -c "cd '$WS' && catkin_make -j2 -DCMAKE_BUILD_TYPE=Release ${CCACHE[*]} \
  -DCMAKE_INSTALL_PREFIX='$PREFIX' install" >"$log" 2>&1 || { show_tail "$log" 60; echo "!! catkin_make install failed" >&2; exit 1; }
for f in share/stereo_ga_pose/kernel/sgp_fitness.cl share/stereo_ga_pose/config/model_4ball.yaml \
  share/stereo_ga_pose/rosbag/sample.bag share/stereo_ga_pose/launch/demo.launch share/stereo_ga_pose/config/servo.yaml \
  share/stereo_ga_pose/launch/servo_sim.launch lib/stereo_ga_pose/plot_servo.py lib/stereo_ga_pose/servo_node \
  lib/libstereo_ga_pose_servo_nodelet.so lib/libstereo_ga_pose_sim_nodelet.so; do
  [ -e "$PREFIX/$f" ] || { echo "!! the install space lacks $f" >&2; exit 1; }
done
# A clean environment: only the install space's setup, from a folder outside the source tree.
run_clean() {
  env -i HOME="$HOME" PATH=/usr/bin:/bin ROS_HOME="$WS/ros_home_install" POCL_CACHE_DIR="$POCL_CACHE_DIR" \
    ${ROS_HOSTNAME:+ROS_HOSTNAME=$ROS_HOSTNAME} ${ROS_IP:+ROS_IP=$ROS_IP} bash -c "cd /tmp && set +u && source '$PREFIX/setup.bash' && $1"
}
out="$WS/install_demo.log"
rc=0
run_clean "roslaunch stereo_ga_pose demo.launch" >"$out" 2>&1 || rc=$?
if ! grep -q "poses published: [1-9]" "$out"; then
  echo "!! the demo from the install space published no pose (roslaunch exit status $rc)" >&2
  show_tail "$out" 60
  exit 1
fi
# The nodelets, as pluginlib finds them: the package's plugin file in the install space, each class's library there.
plugins="$(run_clean "rospack plugins --attrib=plugin nodelet" 2>&1 | awk '$1 == "stereo_ga_pose" {print $2}')"
[ "$plugins" = "$PREFIX/share/stereo_ga_pose/nodelet_plugins.xml" ] ||
  { echo "!! pluginlib finds stereo_ga_pose's nodelets in '$plugins', not the install space" >&2; exit 1; }
for c in StereoGaPoseNodelet:stereo_ga_pose_nodelet PbvsServoNodelet:stereo_ga_pose_servo_nodelet \
  SimStereoCameraNodelet:stereo_ga_pose_sim_nodelet; do
  grep -B2 "stereo_ga_pose/${c%%:*}\"" "$plugins" | grep -q "lib/lib${c#*:}\"" && [ -e "$PREFIX/lib/lib${c#*:}.so" ] ||
    { echo "!! the install space's $plugins does not declare stereo_ga_pose/${c%%:*} in lib${c#*:}" >&2; exit 1; }
done
grep -q "$REPO\|stereo_ga_pose_ws/src" <(run_clean 'echo "$ROS_PACKAGE_PATH:$LD_LIBRARY_PATH"') &&
  { echo "!! the install-space environment still points into the source tree" >&2; exit 1; }
sed -n '/=== stereo_ga_pose replay summary ===/,/compute time/p' "$out" | sed 's/^/   install: /' >&2
# Data files and the OpenCL kernel from the share directory: render a pair, estimate it on OpenCL.
pairs="$WS/install_pairs"
rm -rf "$pairs"
run_clean "rosrun stereo_ga_pose render --out '$pairs' --count 1 --seed 3" >"$WS/install_render.log" 2>&1 ||
  { show_tail "$WS/install_render.log"; echo "!! render from the install space failed" >&2; exit 1; }
run_clean "rosrun stereo_ga_pose estimate --backend opencl --left-info '$pairs/left.yaml' --right-info '$pairs/right.yaml' \
  --model \$(rospack find stereo_ga_pose)/config/model_4ball.yaml '$pairs/left_0000.png' '$pairs/right_0000.png'" \
  >"$WS/install_estimate.log" 2>&1 || { show_tail "$WS/install_estimate.log"; echo "!! estimate from the install space failed" >&2; exit 1; }
if grep -q '"ok":true' "$WS/install_estimate.log" && grep -q "backend opencl (as configured)" "$WS/install_estimate.log"; then
  echo "   install: estimate --backend opencl found its kernel in $PREFIX/share and gave a valid pose" >&2
elif grep -q "no OpenCL platform\|no device" "$WS/install_estimate.log"; then
  echo "   install: no OpenCL device here; the kernel lookup was not exercised" >&2
else
  show_tail "$WS/install_estimate.log"
  echo "!! estimate --backend opencl from the install space did not run on OpenCL" >&2
  exit 1
fi
echo ">> install space: demo and OpenCL kernel work from $PREFIX alone" >&2
