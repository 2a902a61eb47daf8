// Local refinement after the GA: the GA's pose puts each sphere near its blob in both label images; the
// centroids of those blobs, triangulated and aligned to the model (Kabsch), give a sub-pixel pose.
#pragma once

#include <vector>

#include "stereo_ga_pose/core/evaluation.h"

namespace stereo_ga_pose
{
struct RefineParams
{
  bool enabled = true;
  int iterations = 3;
  double window_scale = 1.6;    // blob search window radius, in projected sphere radii
  double min_area_ratio = 0.5;  // blob pixel count / projected disc area accepted for a sphere
  double max_area_ratio = 1.5;
  /// A sphere whose triangulated centre misses the rigid fit by more than this (a partly occluded blob
  /// has a shifted centroid) is dropped and the fit redone, as long as three spheres remain.
  double max_residual_m = 0.002;
  double fitness_tolerance = 0.02;  // refined pose kept unless its fitness drops by more than this
};

struct RefineResult
{
  Pose pose;
  bool ok = false;
  int spheres_used = 0;
  std::vector<int> spheres_kept;  // indices into the model's spheres that the final fit used
  double rms_m = 0.0;             // residual of the rigid alignment
};

RefineResult refineByCentroids(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& start,
                               const RefineParams& params);

}  // namespace stereo_ga_pose
