#include "stereo_ga_pose/core/uncertainty.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace stereo_ga_pose
{
namespace
{
constexpr double kUnrefinedPx = 2.0;

// The spread of the search's own population near its optimum, plus kUnrefinedPx of image error turned into
// metres and radians at this depth (a population that converged to one point still has that much doubt: the
// GA's pose is not sub-pixel, and a frame refinement could not take holds a hidden or clipped ball. On renders
// its unrefined poses that pass the validity rule miss by 3-8 mm at 0.4-0.8 m, about 2 px).
PoseCovariance populationCovariance(const Candidate& c, const ObjectModel& model, const StereoRig& rig)
{
  PoseCovariance C = PoseCovariance::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < c.population.size(); ++i)
  {
    if (c.population_fitness[i] < c.population_fitness[0] - 0.1)
    {
      break;  // only individuals near the optimum say how well it is determined
    }
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = c.population[i].t - c.pose.t;
    const Eigen::AngleAxisd aa((c.population[i].q * c.pose.q.conjugate()).normalized());
    d.tail<3>() = aa.angle() * aa.axis();
    C += d * d.transpose();
    ++used;
  }
  if (used > 0)
  {
    C /= static_cast<double>(used);
  }
  double extent = 0.0;
  for (const auto& s : model.spheres)
  {
    extent = std::max(extent, s.center.norm());
  }
  const double f = rig.fx(0), z = std::max(c.pose.t.z(), 1e-3), px = kUnrefinedPx;
  const double s_xy = px * z / f, s_z = px * z * z / (f * std::abs(rig.baseline()));
  const double s_rot = px * z / (f * std::max(extent, 1e-3));
  const double floor[6] = {s_xy, s_xy, s_z, s_rot, s_rot, s_rot};
  for (int i = 0; i < 6; ++i)
  {
    C(i, i) += floor[i] * floor[i];
  }
  return C;
}
}  // namespace

PoseCovariance estimateCovariance(const Candidate& c, const ObjectModel& model, const StereoRig& rig)
{
  if (!c.refined || c.measurements.size() < 3)
  {
    return populationCovariance(c, model, rig);
  }
  // The refined pose minimizes the weighted reprojection error of the spheres it kept, each blob's centroid
  // weighted by the uncertainty its own rim and area give (measureSpheres). Linearized at the optimum, the
  // pose's covariance is H^-1, H = sum J^T W J. The blobs' sigmas are a model; the fit's own residuals say how
  // well it held in this frame: chi2 / dof estimates the factor they were off by. With four spheres that has
  // only 10 degrees of freedom, so it is pooled with a prior of kPriorDof degrees at 1 (the model right),
  // and it never shrinks the covariance below the model's.
  constexpr double kPriorDof = 8.0;
  const ReprojectionSystem s = reprojectionSystem(rig, c.measurements, c.pose);
  const Eigen::LDLT<PoseCovariance> ldlt(s.H);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
  {
    return populationCovariance(c, model, rig);
  }
  const double dof = std::max(0, s.residuals - 6);
  const double scale = std::max(1.0, (kPriorDof + s.chi2) / (kPriorDof + dof));
  // An error every blob shares, which no residual can show: the rims' shading and blur move all centroids the
  // same way (towards the light, along the smear) in both images. On renders its size per image axis is about
  // kCommonRatio times the blobs' own sigma (per-frame mean of the centre errors, less what independent errors
  // give: 0.075 against 0.076 px clean, 0.29 against 0.32 px with 9 px of blur), so it takes the same scale.
  // It enters as a sandwich term, H^-1 (common common^T) H^-1 sigma_c^2, mostly across the line of sight.
  constexpr double kCommonRatio = 1.1;
  double mean_var = 0.0;
  for (const SphereMeasurement& m : c.measurements)
  {
    mean_var += (m.sigma_px[0].squaredNorm() + m.sigma_px[1].squaredNorm()) / (4.0 * c.measurements.size());
  }
  // Located by sub-pixel edges, the shared error is what shading and blur leave in the half-way crossings once
  // the rim's colour is unmixed: it grows steeply with the measured edge width w (blur, JPEG's chroma, defocus),
  // kShadingShiftPx w^2.5 along each image axis. Part of it the two views do not share (each sees the shading
  // from its own side): a disparity error common to all spheres, kDisparityShiftPx w^2.5. Both sizes, with the
  // edges' variance ratios (edges.h), were set on renders so that the position NEES of clean, blurred,
  // dim-and-noisy and half-occluded frames comes out consistent (docs/method.md, "Covariance").
  constexpr double kShadingShiftPx = 0.015, kDisparityShiftPx = 0.006, kWidthPower = 2.5;
  double width = 0.0;
  int edges = 0;
  for (const SphereMeasurement& m : c.measurements)
  {
    for (int cam = 0; cam < 2; ++cam)
    {
      width += m.edge_width_px[cam];
      edges += m.edge_width_px[cam] > 0.0 ? 1 : 0;
    }
  }
  const bool all_edges = edges == 2 * static_cast<int>(c.measurements.size());
  double common_var = kCommonRatio * kCommonRatio * mean_var * scale, disparity_var = 0.0;
  if (all_edges)
  {
    const double w2 = std::pow(std::max(0.5, width / edges), 2.0 * kWidthPower);  // (w^2.5)^2
    common_var = kShadingShiftPx * kShadingShiftPx * w2 * scale;
    disparity_var = kDisparityShiftPx * kDisparityShiftPx * w2 * scale;
  }
  const Eigen::Matrix<double, 6, 1> du = ldlt.solve(s.common_u), dv = ldlt.solve(s.common_v);
  const Eigen::Matrix<double, 6, 1> dd = ldlt.solve(s.common_disparity);
  const PoseCovariance Hinv = ldlt.solve(PoseCovariance::Identity());
  return scale * Hinv * s.meat * Hinv + common_var * (du * du.transpose() + dv * dv.transpose()) +
         disparity_var * dd * dd.transpose();
}

}  // namespace stereo_ga_pose
