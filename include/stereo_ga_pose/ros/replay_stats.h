// Statistics of a replay against ground truth: poses matched to /ground_truth/pose by stamp, errors, valid
// fraction, rate. Shared by the demo's pose_evaluator and the bag-replay rostest so both judge alike.
#pragma once

#include <geometry_msgs/PoseStamped.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/core/statistics.h"

namespace stereo_ga_pose
{
class ReplayStats
{
 public:
  void addGroundTruth(const geometry_msgs::PoseStamped& gt) { truth_[gt.header.stamp] = gt.pose; }
  void addEstimate(const Estimate& e)
  {
    ++estimates_;
    valid_ += e.valid;
    compute_ms_.push_back(e.compute_ms);
  }
  void addPose(const geometry_msgs::PoseStamped& p)
  {
    poses_.push_back(p);
    frame_ids_.push_back(p.header.frame_id);
  }

  struct Summary
  {
    std::size_t truth_frames = 0, estimates = 0, valid = 0, poses = 0, matched = 0, within = 0;
    double median_t_mm = 0, max_t_mm = 0, median_r_deg = 0, max_r_deg = 0, median_compute_ms = 0, rate_hz = 0;
  };

  /// `t_mm`, `r_deg`: the tolerance that counts a pose as within.
  Summary summarize(double t_mm, double r_deg) const
  {
    Summary s;
    s.truth_frames = truth_.size();
    s.estimates = estimates_;
    s.valid = valid_;
    s.poses = poses_.size();
    std::vector<double> te, re;
    for (const auto& p : poses_)
    {
      const auto it = truth_.find(p.header.stamp);
      if (it == truth_.end())
      {
        continue;
      }
      ++s.matched;
      const auto& a = p.pose.position;
      const auto& b = it->second.position;
      const double t = 1000.0 * std::sqrt(std::pow(a.x - b.x, 2) + std::pow(a.y - b.y, 2) + std::pow(a.z - b.z, 2));
      const auto& qa = p.pose.orientation;
      const auto& qb = it->second.orientation;
      const double dot = std::abs(qa.x * qb.x + qa.y * qb.y + qa.z * qb.z + qa.w * qb.w);
      const double r = 2.0 * std::acos(std::min(1.0, dot)) * 180.0 / M_PI;
      te.push_back(t);
      re.push_back(r);
      s.within += t <= t_mm && r <= r_deg;
    }
    s.median_t_mm = median(te);
    s.median_r_deg = median(re);
    s.max_t_mm = te.empty() ? 0 : *std::max_element(te.begin(), te.end());
    s.max_r_deg = re.empty() ? 0 : *std::max_element(re.begin(), re.end());
    s.median_compute_ms = median(compute_ms_);
    if (poses_.size() > 1)
    {
      const double span = (poses_.back().header.stamp - poses_.front().header.stamp).toSec();
      s.rate_hz = span > 0 ? (poses_.size() - 1) / span : 0.0;
    }
    return s;
  }
  const std::vector<std::string>& frameIds() const { return frame_ids_; }

 private:
  std::map<ros::Time, geometry_msgs::Pose> truth_;
  std::vector<geometry_msgs::PoseStamped> poses_;
  std::vector<std::string> frame_ids_;
  std::vector<double> compute_ms_;
  std::size_t estimates_ = 0, valid_ = 0;
};

}  // namespace stereo_ga_pose
