// Statistics of a replay against ground truth: poses matched to /ground_truth/pose by stamp, errors, valid
// fraction, rate. Shared by the demo's pose_evaluator and the bag-replay rostest so both judge alike.
#pragma once

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>

#include <Eigen/Geometry>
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
  /// The node's pose_with_covariance: NEES against the truth at the same stamp.
  void addPoseWithCovariance(const geometry_msgs::PoseWithCovarianceStamped& p)
  {
    covariances_[p.header.stamp] = p.pose;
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
    /// Over the poses with a covariance and a truth: NEES mean and the share above kNees95Bound3 (position:
    /// the 3x3 block; rotation: the rotation vector of estimate * truth^-1, rotations about the parent frame's
    /// fixed axes, against the lower 3x3 block). Consistent: mean 3, 5 % above.
    std::size_t nees_frames = 0;
    double nees_position_mean = 0, nees_position_above95 = 0, nees_rotation_mean = 0, nees_rotation_above95 = 0;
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
    for (const auto& [stamp, pc] : covariances_)
    {
      const auto it = truth_.find(stamp);
      if (it == truth_.end())
      {
        continue;
      }
      const auto& a = pc.pose;
      const auto& b = it->second;
      const Eigen::Vector3d dt(a.position.x - b.position.x, a.position.y - b.position.y, a.position.z - b.position.z);
      const Eigen::Quaterniond qa(a.orientation.w, a.orientation.x, a.orientation.y, a.orientation.z);
      const Eigen::Quaterniond qb(b.orientation.w, b.orientation.x, b.orientation.y, b.orientation.z);
      const Eigen::AngleAxisd turn((qa.normalized() * qb.normalized().conjugate()).normalized());
      const Eigen::Vector3d dr = turn.angle() * turn.axis();
      const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> C(pc.covariance.data());
      const double np = nees3(dt, C.topLeftCorner<3, 3>()), nr = nees3(dr, C.bottomRightCorner<3, 3>());
      ++s.nees_frames;
      s.nees_position_mean += np;
      s.nees_rotation_mean += nr;
      s.nees_position_above95 += np > kNees95Bound3;
      s.nees_rotation_above95 += nr > kNees95Bound3;
    }
    if (s.nees_frames > 0)
    {
      const double n = static_cast<double>(s.nees_frames);
      s.nees_position_mean /= n;
      s.nees_rotation_mean /= n;
      s.nees_position_above95 /= n;
      s.nees_rotation_above95 /= n;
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
  std::map<ros::Time, geometry_msgs::PoseWithCovariance> covariances_;
  std::vector<geometry_msgs::PoseStamped> poses_;
  std::vector<std::string> frame_ids_;
  std::vector<double> compute_ms_;
  std::size_t estimates_ = 0, valid_ = 0;
};

}  // namespace stereo_ga_pose
