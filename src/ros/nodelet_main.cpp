// A standalone node that only loads one of this package's nodelets into its process (remappings and private
// parameters pass through), as stereo_image_proc's nodes do. Built once per nodelet: SGP_NODE_NAME is the
// default node name, SGP_NODELET_CLASS the nodelet (stereo_ga_pose_node, servo_node, sim_stereo_camera).
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv)
{
  ros::init(argc, argv, SGP_NODE_NAME);
  nodelet::Loader loader(false);
  nodelet::M_string remappings(ros::names::getRemappings());
  nodelet::V_string args(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), SGP_NODELET_CLASS, remappings, args))
  {
    ROS_FATAL("could not load the nodelet %s (is the package built and sourced?)", SGP_NODELET_CLASS);
    return 1;
  }
  ros::spin();
  return 0;
}
