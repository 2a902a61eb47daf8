#include "stereo_ga_pose/backends/device_buffers.h"

#include <algorithm>

#include "sgp_fitness.h"
#include "sgp_ga.h"
#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace device_buffers
{
int maxPopulation() { return SGP_MAX_POPULATION; }

std::vector<double> packConfig(const EvaluationSetup& s)
{
  if (s.rig.isRaw())
  {
    throw BackendUnavailable(
        "raw input (each camera through its K and D) is not in the device kernels yet: they "
        "project rectified cameras through P; use input: rectified or the cpu backend");
  }
  if (s.spheres.size() > SGP_MAX_SPHERES || s.inner_offsets.size() > SGP_MAX_POINTS ||
      s.outer_offsets.size() > SGP_MAX_POINTS)
  {
    throw ConfigError("the device kernels take at most " + std::to_string(SGP_MAX_SPHERES) + " spheres and " +
                      std::to_string(SGP_MAX_POINTS) + " points per area");
  }
  std::vector<double> c(SGP_CFG_SIZE, 0.0);
  c[SGP_CFG_NUM_SPHERES] = static_cast<double>(s.spheres.size());
  c[SGP_CFG_N_INNER] = static_cast<double>(s.inner_offsets.size());
  c[SGP_CFG_N_OUTER] = static_cast<double>(s.outer_offsets.size());
  for (int k = 0; k < 2; ++k)
  {
    const CameraCalibration& cam = s.rig.camera(k);
    if (cam.width > SGP_MAX_WIDTH || cam.height > SGP_MAX_HEIGHT)
    {
      throw ConfigError("the device kernels take images up to " + std::to_string(SGP_MAX_WIDTH) + "x" +
                        std::to_string(SGP_MAX_HEIGHT) + ", got " + std::to_string(cam.width) + "x" +
                        std::to_string(cam.height));
    }
    double* d = c.data() + SGP_CFG_CAM0 + k * SGP_CFG_CAM_SIZE;
    std::copy(cam.P.begin(), cam.P.end(), d);
    d[12] = s.rig.centre(k).x();
    d[13] = s.rig.centre(k).y();
    d[14] = s.rig.centre(k).z();
    d[15] = cam.width;
    d[16] = cam.height;
  }
  for (std::size_t i = 0; i < s.spheres.size(); ++i)
  {
    double* d = c.data() + SGP_CFG_SPHERES + i * SGP_CFG_SPHERE_SIZE;
    d[0] = s.spheres[i].center.x();
    d[1] = s.spheres[i].center.y();
    d[2] = s.spheres[i].center.z();
    d[3] = s.spheres[i].radius;
    d[4] = s.spheres[i].color_bit;
  }
  for (std::size_t i = 0; i < s.inner_offsets.size(); ++i)
  {
    c[SGP_CFG_INNER_X + i] = s.inner_offsets[i].x();
    c[SGP_CFG_INNER_Y + i] = s.inner_offsets[i].y();
  }
  for (std::size_t i = 0; i < s.outer_offsets.size(); ++i)
  {
    c[SGP_CFG_OUTER_X + i] = s.outer_offsets[i].x();
    c[SGP_CFG_OUTER_Y + i] = s.outer_offsets[i].y();
  }
  return c;
}

std::vector<std::uint8_t> packLabels(const EvaluationSetup& s, const LabelImage& left, const LabelImage& right)
{
  const LabelImage* l[2] = {&left, &right};
  std::vector<std::uint8_t> out;
  for (int k = 0; k < 2; ++k)
  {
    const cv::Mat& m = l[k]->bits;
    if (m.cols != s.rig.camera(k).width || m.rows != s.rig.camera(k).height || m.type() != CV_8UC1)
    {
      throw InputError(std::string(k == 0 ? "left" : "right") + " label image does not match its calibration");
    }
    for (int y = 0; y < m.rows; ++y)
    {
      out.insert(out.end(), m.ptr<std::uint8_t>(y), m.ptr<std::uint8_t>(y) + m.cols);
    }
  }
  return out;
}

void packPoses(const std::vector<Pose>& poses, std::vector<double>& out)
{
  out.resize(poses.size() * SGP_POSE_SIZE);
  for (std::size_t i = 0; i < poses.size(); ++i)
  {
    const Eigen::Matrix3d R = poses[i].rotationMatrix();
    double* d = out.data() + i * SGP_POSE_SIZE;
    for (int r = 0; r < 3; ++r)
    {
      for (int c = 0; c < 3; ++c)
      {
        d[3 * r + c] = R(r, c);
      }
    }
    d[9] = poses[i].t.x();
    d[10] = poses[i].t.y();
    d[11] = poses[i].t.z();
  }
}

void unpackCounts(const std::vector<std::int32_t>& raw, const EvaluationSetup& s, std::vector<StereoCounts>& out)
{
  const std::size_t n = raw.size() / SGP_COUNTS_SIZE;
  out.resize(n);
  const int points = s.pointsPerCamera();
  for (std::size_t i = 0; i < n; ++i)
  {
    for (int k = 0; k < 2; ++k)
    {
      out[i].cam[k].inner_hits = raw[i * SGP_COUNTS_SIZE + 2 * k];
      out[i].cam[k].outer_hits = raw[i * SGP_COUNTS_SIZE + 2 * k + 1];
      out[i].cam[k].points = points;
    }
  }
}
int gaOutputLayout(const GaRequest& request, int population, std::vector<int>* level_out, int* final_out)
{
  level_out->clear();
  int size = 0;
  for (const GaLevelRequest& l : request.levels)
  {
    level_out->push_back(size);
    size += SGP_GA_LEVEL_OUT_SIZE(l.generations);
  }
  *final_out = size;
  return size + SGP_GA_FINAL_OUT_SIZE(population);
}

std::vector<double> gaRunInput(const GaRequest& request, std::size_t level, int population, int* num_seeds)
{
  std::vector<double> in(request.levels[level].space.begin(), request.levels[level].space.end());
  *num_seeds = level == 0 ? static_cast<int>(std::min<std::size_t>(request.seeds.size(), population)) : 0;
  for (int i = 0; i < *num_seeds; ++i)
  {
    in.insert(in.end(), request.seeds[i].begin(), request.seeds[i].end());
  }
  return in;
}

namespace
{
Genome genomeAt(const std::vector<double>& res, std::size_t at)
{
  Genome g;
  for (int k = 0; k < 6; ++k)
  {
    g[k] = static_cast<std::uint32_t>(res[at + k]);
  }
  return g;
}
}  // namespace

void unpackGaOutcome(const GaRequest& request, const std::vector<double>& res, const std::vector<int>& level_out,
                     int final_out, int n, const EvaluationSetup& setup, GaOutcome* out)
{
  out->levels.clear();
  for (std::size_t l = 0; l < request.levels.size(); ++l)
  {
    const int at = level_out[l], g = request.levels[l].generations;
    GaLevelOutcome o;
    o.generations = static_cast<int>(res[at]);
    for (int k = 0; k <= o.generations; ++k)
    {
      o.best_fitness.push_back(res[at + 1 + k]);
      o.best_genome.push_back(genomeAt(res, at + 1 + (g + 1) + 6 * k));
    }
    out->levels.push_back(o);
  }
  out->population.resize(n);
  out->fitness.resize(n);
  for (int i = 0; i < n; ++i)
  {
    out->population[i] = genomeAt(res, final_out + 6 * i);
    out->fitness[i] = res[final_out + 6 * n + i];
  }
  std::vector<std::int32_t> c(SGP_COUNTS_SIZE);
  for (int k = 0; k < SGP_COUNTS_SIZE; ++k)
  {
    c[k] = static_cast<std::int32_t>(res[final_out + 7 * n + k]);
  }
  std::vector<StereoCounts> sc;
  unpackCounts(c, setup, sc);
  out->best_counts = sc[0];
}
}  // namespace device_buffers
}  // namespace stereo_ga_pose
