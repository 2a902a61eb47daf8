#include "color_services.h"

#include <cv_bridge/cv_bridge.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "stereo_ga_pose/core/color_calibration.h"
#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
ColorServices::ColorServices(ros::NodeHandle& nh, std::mutex& mutex, std::string node_name, const ObjectModel& model,
                             std::string model_path, std::string colors_file, std::string default_name, Apply apply,
                             CurrentRig rig)
    : mutex_(mutex),
      name_(std::move(node_name)),
      model_(model),
      model_path_(std::move(model_path)),
      colors_file_(std::move(colors_file)),
      default_name_(std::move(default_name)),
      apply_(std::move(apply)),
      rig_(std::move(rig))
{
  calibrate_service_ = nh.advertiseService("calibrate_colors", &ColorServices::calibrate, this);
  set_color_service_ = nh.advertiseService("set_color", &ColorServices::setColor, this);
  save_service_ = nh.advertiseService("save_colors", &ColorServices::save, this);
}

bool ColorServices::write(const ObjectModel& m, const std::string& what, std::string* message) const
{
  const std::string path = colorsFile();
  try
  {
    m.saveFile(path, model_path_ + " with its colours " + what + " by " + name_);
  }
  catch (const ConfigError& e)
  {
    *message = std::string(e.what()) + " (~colors_file)";
    return false;
  }
  *message = "written to " + path +
             (colors_file_.empty() ? " (to load it at start: set ~colors_file to it, or give it as the model)"
                                   : " (loaded at start)");
  return true;
}

bool ColorServices::save(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  std::lock_guard<std::mutex> lock(mutex_);
  std::string where;
  res.success = write(model_, "saved from ~save_colors", &where);
  res.message = res.success ? "colours in force " + where + ": " + colorsText() : where;
  ROS_INFO("%s: ~save_colors: %s", name_.c_str(), res.message.c_str());
  return true;
}

void ColorServices::rememberValid(const sensor_msgs::ImageConstPtr& l, const sensor_msgs::ImageConstPtr& r,
                                  PixelOrder order, const Pose& search_pose)
{
  valid_left_ = l;
  valid_right_ = r;
  valid_order_ = order;
  valid_search_pose_ = search_pose;
  valid_time_ = ros::WallTime::now();
}

void ColorServices::forgetValid()
{
  valid_left_.reset();
  valid_right_.reset();
}

std::string ColorServices::colorsText() const
{
  std::string out;
  for (const ColorClass& c : model_.colors)
  {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s%s: hue [%.1f, %.1f] S >= %.2f V >= %.2f", out.empty() ? "" : "; ",
                  c.name.c_str(), c.hue_lo_deg, c.hue_hi_deg, c.min_saturation, c.min_value);
    out += buf;
  }
  return out;
}

std::string ColorServices::colorsFile() const
{
  if (!colors_file_.empty())
  {
    return colors_file_;
  }
  const char* ros_home = std::getenv("ROS_HOME");
  const char* home = std::getenv("HOME");
  return std::string(ros_home ? ros_home : (std::string(home ? home : ".") + "/.ros")) + "/" + default_name_;
}

bool ColorServices::calibrate(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  std::lock_guard<std::mutex> lock(mutex_);
  res.success = false;
  const StereoRig* rig = rig_();
  if (!rig || !valid_left_ || (ros::WallTime::now() - valid_time_).toSec() > 2.0)
  {
    res.message =
        "no valid pose in the last 2 s: point the cameras at the marker until the node finds it (the "
        "model's windows must find it once; else run calibrate_colors with --boxes on saved images)";
    return true;
  }
  try
  {
    const cv::Mat images[2] = {cv_bridge::toCvShare(valid_left_)->image, cv_bridge::toCvShare(valid_right_)->image};
    std::vector<ColorSamples> samples;
    sampleAtPose(model_, *rig, images, valid_order_, valid_search_pose_, &samples);
    const ColorCalibration cal = fitColors(model_, samples);
    ObjectModel fitted = model_;
    fitted.colors = cal.colors();
    std::string where;
    if (!write(fitted, "refitted by ~calibrate_colors", &where))
    {
      res.message = where;
      return true;
    }
    apply_(fitted.colors);
    res.success = true;
    res.message = "refitted and in use; " + where + ": " + colorsText();
    ROS_INFO("%s: ~calibrate_colors: %s", name_.c_str(), res.message.c_str());
  }
  catch (const std::exception& e)
  {
    res.message = std::string("cannot fit the colours: ") + e.what();
  }
  return true;
}

bool ColorServices::setColor(SetColor::Request& req, SetColor::Response& res)
{
  std::lock_guard<std::mutex> lock(mutex_);
  res.success = false;
  std::vector<ColorClass> colors = model_.colors;
  const auto it = std::find_if(colors.begin(), colors.end(), [&](const ColorClass& c) { return c.name == req.name; });
  const auto inRange = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (it == colors.end())
  {
    res.message = "field 'name': the model has no colour '" + clipped(req.name) + "' (" + colorsText() + ")";
  }
  else if (!inRange(req.hue_lo_deg, 0.0f, 360.0f) || !inRange(req.hue_hi_deg, 0.0f, 360.0f))
  {
    res.message = "fields 'hue_lo_deg', 'hue_hi_deg' must be hues in [0, 360] degrees";
  }
  else if (!inRange(req.min_saturation, 0.0f, 1.0f) || !inRange(req.min_value, 0.0f, 1.0f))
  {
    res.message = "fields 'min_saturation', 'min_value' must be in [0, 1]";
  }
  else
  {
    it->hue_lo_deg = req.hue_lo_deg;
    it->hue_hi_deg = req.hue_hi_deg;
    it->min_saturation = req.min_saturation;
    it->min_value = req.min_value;
    apply_(colors);
    res.success = true;
    res.message = colorsText() + " (in use; ~save_colors keeps them)";
  }
  return true;
}

}  // namespace stereo_ga_pose
