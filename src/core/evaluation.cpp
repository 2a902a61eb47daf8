#include "stereo_ga_pose/core/evaluation.h"

#include <cmath>

namespace stereo_ga_pose
{
double cameraFitness(const CameraCounts& c)
{
  return c.points > 0 ? static_cast<double>(c.inner_hits - c.outer_hits) / static_cast<double>(c.points) : 0.0;
}

double fitnessFromCounts(const StereoCounts& c) { return 0.5 * (cameraFitness(c.cam[0]) + cameraFitness(c.cam[1])); }

EvaluationSetup EvaluationSetup::build(const ObjectModel& model, const StereoRig& rig)
{
  EvaluationSetup s;
  s.rig = rig;
  for (const auto& sp : model.spheres)
  {
    s.spheres.push_back({sp.center, sp.radius, static_cast<std::uint8_t>(1u << sp.color)});
  }
  const auto ring = [](int n, const std::vector<double>& radii, double phase)
  {
    std::vector<Eigen::Vector2d> out;
    for (int k = 0; k < n; ++k)
    {
      const double a = 2.0 * M_PI * (k + phase) / n;
      const double r = radii[k % radii.size()];
      out.emplace_back(r * std::cos(a), r * std::sin(a));
    }
    return out;
  };
  s.inner_offsets = ring(model.sampling.inner_points, model.sampling.inner_radii, 0.0);
  s.outer_offsets = ring(model.sampling.outer_points, model.sampling.outer_radii, 0.5);
  return s;
}

StereoCounts countPose(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& pose,
                       std::vector<EvaluationPoint>* points)
{
  StereoCounts counts;
  const Eigen::Matrix3d R = pose.q.normalized().toRotationMatrix();
  for (int cam = 0; cam < 2; ++cam)
  {
    CameraCounts& cc = counts.cam[cam];
    cc.points = setup.pointsPerCamera();
    const cv::Mat& img = labels[cam].bits;
    for (std::size_t si = 0; si < setup.spheres.size(); ++si)
    {
      const auto& sp = setup.spheres[si];
      Eigen::Vector2d uv;
      double rx = 0.0, ry = 0.0;
      const bool visible = projectTerm(setup, R, pose, si, cam, &uv, &rx, &ry);
      for (int area = 0; area < 2; ++area)
      {
        const bool inner = area == 0;
        const auto& offsets = inner ? setup.inner_offsets : setup.outer_offsets;
        for (const auto& o : offsets)
        {
          EvaluationPoint ep{cam, static_cast<int>(si), inner, false, 0, 0, false};
          if (visible && setup.rig.isRaw())
          {
            float fu = 0.0f, fv = 0.0f;
            distortToPixel(setup.rig.pointDistortion(cam), rawCoordinate(uv.x(), rx, o.x()),
                           rawCoordinate(uv.y(), ry, o.y()), &fu, &fv);
            ep.in_image =
                fu >= 0.0f && fv >= 0.0f && fu < static_cast<float>(img.cols) && fv < static_cast<float>(img.rows);
            ep.u = ep.in_image ? pixelOf(fu) : -1;
            ep.v = ep.in_image ? pixelOf(fv) : -1;
            ep.hit = ep.in_image && (img.at<std::uint8_t>(ep.v, ep.u) & sp.color_bit) != 0;
          }
          else if (visible)
          {
            ep.u = pixelOf(pointCoordinate(uv.x(), rx, o.x()));
            ep.v = pixelOf(pointCoordinate(uv.y(), ry, o.y()));
            ep.in_image = ep.u >= 0 && ep.v >= 0 && ep.u < img.cols && ep.v < img.rows;
            ep.hit = ep.in_image && (img.at<std::uint8_t>(ep.v, ep.u) & sp.color_bit) != 0;
          }
          if (ep.hit)
          {
            ++(inner ? cc.inner_hits : cc.outer_hits);
          }
          if (points)
          {
            points->push_back(ep);
          }
        }
      }
    }
  }
  return counts;
}

}  // namespace stereo_ga_pose
