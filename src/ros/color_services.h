// The node's colour services: ~calibrate_colors refits every colour to the balls at the latest valid pose and
// writes the model to ~colors_file; ~set_color sets one colour's window; ~save_colors writes the colours in force
// to ~colors_file. The first two hand the new colours to the node. Writes are atomic and never follow a symlink
// or replace a file this package did not write (ObjectModel::saveFile); the node loads ~colors_file at start.
#pragma once

#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <stereo_ga_pose/SetColor.h>

#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/color.h"
#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/pose.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
class ColorServices
{
 public:
  /// Called, under the node's lock, with the new colours to estimate with from the next frame.
  using Apply = std::function<void(const std::vector<ColorClass>&)>;
  /// The rig the node estimates with now (null while it has no estimator), read under the node's lock.
  using CurrentRig = std::function<const StereoRig*()>;

  /// Advertises the services on `nh` (the node's private namespace; with several models, ~<frame_id>). `mutex` is
  /// the node's lock, taken by each call; `model` the model in use (its colours are read; the node changes them
  /// through `apply`), loaded from `model_path`; `colors_file` where ~calibrate_colors writes (empty:
  /// $ROS_HOME/`default_name`), loaded at start when set; `rig` the rig the poses are found with.
  ColorServices(ros::NodeHandle& nh, std::mutex& mutex, std::string node_name, const ObjectModel& model,
                std::string model_path, std::string colors_file, std::string default_name, Apply apply, CurrentRig rig);

  /// A frame with a valid pose (under the node's lock): its messages (kept, not copied) and the pose in the search
  /// frame, for ~calibrate_colors.
  void rememberValid(const sensor_msgs::ImageConstPtr& l, const sensor_msgs::ImageConstPtr& r, PixelOrder order,
                     const Pose& search_pose);
  /// The colours changed, or the estimator went: the kept frame no longer matches them.
  void forgetValid();

 private:
  bool calibrate(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool setColor(SetColor::Request& req, SetColor::Response& res);
  bool save(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  /// Writes `m` to colorsFile(); the reply's message (the path, or why not).
  bool write(const ObjectModel& m, const std::string& what, std::string* message) const;
  std::string colorsText() const;
  std::string colorsFile() const;

  std::mutex& mutex_;
  std::string name_;
  const ObjectModel& model_;
  std::string model_path_, colors_file_, default_name_;
  Apply apply_;
  CurrentRig rig_;
  ros::ServiceServer calibrate_service_, set_color_service_, save_service_;
  sensor_msgs::ImageConstPtr valid_left_, valid_right_;
  PixelOrder valid_order_ = PixelOrder::BGR;
  Pose valid_search_pose_;
  ros::WallTime valid_time_;
};

}  // namespace stereo_ga_pose
