#include "stereo_ga_pose/core/evaluation.h"

#include <algorithm>
#include <cmath>

#include "sgp_ga.h"

namespace stereo_ga_pose
{
double cameraFitness(const CameraCounts& c)
{
  return c.points > 0 ? static_cast<double>(c.inner_hits - c.outer_hits) / static_cast<double>(c.points) : 0.0;
}

// The formula the device GAs rank with (kernel/sgp_ga.h), so host and device fitness agree to the bit.
double fitnessFromCounts(const StereoCounts& c)
{
  return sgp_fitness_value(c.cam[0].inner_hits, c.cam[0].outer_hits, c.cam[0].points, c.cam[1].inner_hits,
                           c.cam[1].outer_hits, c.cam[1].points);
}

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

RawStencil RawStencil::of(const EvaluationSetup& setup)
{
  RawStencil s;
  double mx = 0.0, my = 0.0;
  for (const auto* set : {&setup.inner_offsets, &setup.outer_offsets})
  {
    for (const Eigen::Vector2d& o : *set)
    {
      mx = std::max(mx, std::abs(static_cast<double>(static_cast<float>(o.x()))));
      my = std::max(my, std::abs(static_cast<double>(static_cast<float>(o.y()))));
    }
  }
  // A pattern on one line (all |o.y| = 0) still needs a non-degenerate stencil: its terms in oy are then unused.
  mx = mx > 0.0 ? mx : 1.0;
  my = my > 0.0 ? my : 1.0;
  s.mx = static_cast<float>(mx);
  s.my = static_cast<float>(my);
  s.ix = static_cast<float>(0.5 / mx);
  s.iy = static_cast<float>(0.5 / my);
  s.ixx = static_cast<float>(0.5 / (mx * mx));
  s.iyy = static_cast<float>(0.5 / (my * my));
  s.ixy = static_cast<float>(1.0 / (mx * my));
  return s;
}

namespace
{
SGP_FMA_CLONES void sphereQuadratics(const PointDistortion& d, const RawStencil& s, double cx, double cy, double rx,
                                     double ry, float qu[6], float qv[6])
{
  float fu[kRawStencilPoints], fv[kRawStencilPoints];
  for (int k = 0; k < kRawStencilPoints; ++k)
  {
    distortToPixel(d, rawCoordinate(cx, rx, kRawStencilX[k] * s.mx), rawCoordinate(cy, ry, kRawStencilY[k] * s.my),
                   &fu[k], &fv[k]);
  }
  rawQuadratic(fu, s, qu);
  rawQuadratic(fv, s, qv);
}
}  // namespace

void rawSphereQuadratics(const PointDistortion& d, const RawStencil& s, double cx, double cy, double rx, double ry,
                         float qu[6], float qv[6])
{
  sphereQuadratics(d, s, cx, cy, rx, ry, qu, qv);
}

namespace
{
SGP_FMA_CLONES StereoCounts countPoseImpl(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& pose,
                                          std::vector<EvaluationPoint>* points)
{
  StereoCounts counts;
  const Eigen::Matrix3d R = pose.rotationMatrix();
  const RawStencil stencil = setup.rig.isRaw() ? RawStencil::of(setup) : RawStencil();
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
      float qu[6] = {}, qv[6] = {};
      if (visible && setup.rig.isRaw())
      {
        sphereQuadratics(setup.rig.pointDistortion(cam), stencil, uv.x(), uv.y(), rx, ry, qu, qv);
      }
      for (int area = 0; area < 2; ++area)
      {
        const bool inner = area == 0;
        const auto& offsets = inner ? setup.inner_offsets : setup.outer_offsets;
        for (const auto& o : offsets)
        {
          EvaluationPoint ep{cam, static_cast<int>(si), inner, false, 0, 0, false};
          if (visible && setup.rig.isRaw())
          {
            const float ox = static_cast<float>(o.x()), oy = static_cast<float>(o.y());
            const float fu = rawPoint(qu, ox, oy), fv = rawPoint(qv, ox, oy);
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

}  // namespace

StereoCounts countPose(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& pose,
                       std::vector<EvaluationPoint>* points)
{
  return countPoseImpl(setup, labels, pose, points);
}

double fitnessWithoutRings(const EvaluationSetup& setup, const LabelImage labels[2], const Pose& pose,
                           const std::vector<int>& spheres)
{
  std::vector<EvaluationPoint> points;
  StereoCounts c = countPoseImpl(setup, labels, pose, &points);
  for (const EvaluationPoint& p : points)
  {
    if (!p.inner && p.hit && std::find(spheres.begin(), spheres.end(), p.sphere) != spheres.end())
    {
      --c.cam[p.camera].outer_hits;
    }
  }
  return fitnessFromCounts(c);
}

}  // namespace stereo_ga_pose
