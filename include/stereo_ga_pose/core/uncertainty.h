// The covariance of an estimate, from this frame's evidence: a refined pose propagates centroid error
// through the triangulation and the rigid fit of the spheres the fit kept; an unrefined one takes the spread
// of its own search's population near the optimum, with a quarter-pixel floor.
#pragma once

#include <Eigen/Core>

#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/search_strategy.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
using PoseCovariance = Eigen::Matrix<double, 6, 6>;  // (x, y, z, rotation about x, y, z): m^2, rad^2

/// Refined: (sum over kept spheres of J^T W J)^-1. Otherwise: the candidate's population spread plus floor.
PoseCovariance estimateCovariance(const Candidate& c, const ObjectModel& model, const StereoRig& rig);

}  // namespace stereo_ga_pose
