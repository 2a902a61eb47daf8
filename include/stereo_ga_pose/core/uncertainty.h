// The covariance of an estimate, from this frame's evidence: a refined pose inverts the normal equations of its
// weighted reprojection fit (each blob's uncertainty read off its rim and area), scaled up by the fit's own
// residuals where they exceed that model; an unrefined one takes the spread of its own search's population near
// the optimum, with a quarter-pixel floor.
#pragma once

#include <Eigen/Core>

#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/search_strategy.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
using PoseCovariance = Eigen::Matrix<double, 6, 6>;  // (x, y, z, rotation about x, y, z): m^2, rad^2

/// Refined: max(1, pooled chi2 / dof) (sum J^T W J)^-1 over the kept spheres' blobs in both images. Otherwise:
/// the candidate's population spread plus floor.
PoseCovariance estimateCovariance(const Candidate& c, const ObjectModel& model, const StereoRig& rig);

}  // namespace stereo_ga_pose
