// The standalone node: only loads the StereoGaPoseNodelet into this process (remappings and private
// parameters pass through), as stereo_image_proc's nodes do.
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv)
{
  ros::init(argc, argv, "stereo_ga_pose");
  nodelet::Loader loader(false);
  nodelet::M_string remappings(ros::names::getRemappings());
  nodelet::V_string args(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), "stereo_ga_pose/StereoGaPoseNodelet", remappings, args))
  {
    ROS_FATAL("could not load the nodelet stereo_ga_pose/StereoGaPoseNodelet (is the package built and sourced?)");
    return 1;
  }
  ros::spin();
  return 0;
}
