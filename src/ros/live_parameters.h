// The live (dynamic_reconfigure) parameters: between the generated Config and the schema's fields (names in
// cfg/StereoGaPose.cfg, checked against the schema by test_params), and the write-back of each live change to
// its schema path, which is what a restart reads.
#pragma once

#include <ros/ros.h>

#include "stereo_ga_pose/StereoGaPoseConfig.h"
#include "stereo_ga_pose/core/estimator_params.h"

namespace stereo_ga_pose
{
using Config = stereo_ga_pose::StereoGaPoseConfig;

/// Every field set (the generated Config leaves its groups' bools uninitialized otherwise).
Config toConfig(const EstimatorParams& p);
EstimatorParams fromConfig(const Config& c, EstimatorParams p);

/// Writes each live parameter that differs between `before` and `after` to its schema path under `pnh`
/// (e.g. ~ga/population), so a respawned or reloaded node starts with what was tuned and `rosparam dump`
/// stays a valid parameter file. True when one of them needs a new estimator.
bool writeLiveChanges(ros::NodeHandle& pnh, const EstimatorParams& before, const EstimatorParams& after);

}  // namespace stereo_ga_pose
