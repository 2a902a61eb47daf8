// The image region a tracked search can touch: classification of a tracked frame is limited to it, which
// is most of the tracking speed-up (docs/method.md, "Tracking").
#pragma once

#include <opencv2/core.hpp>

#include "stereo_ga_pose/core/estimator_params.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/core/stereo_rig.h"

namespace stereo_ga_pose
{
/// Every evaluation point of any pose within the tracking window around `last` projects inside the returned
/// rectangle of camera `cam` (clipped to the image); the whole image when that cannot be bounded.
cv::Rect trackingRegion(const StereoRig& rig, int cam, const ObjectModel& model, const EstimatorParams& params,
                        const Pose& last);

}  // namespace stereo_ga_pose
