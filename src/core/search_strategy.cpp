#include "stereo_ga_pose/core/search_strategy.h"

#include <algorithm>
#include <atomic>
#include <chrono>

#include "stereo_ga_pose/core/refinement.h"

namespace stereo_ga_pose
{
namespace
{
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::uint64_t nextLabelsId()
{
  static std::atomic<std::uint64_t> next{1};
  return next++;
}

// The population near the run's best, best first: what the unrefined covariance reads.
void keepPopulation(const GeneticSearch& ga, Candidate* c)
{
  const auto& pop = ga.population();
  const auto& fit = ga.populationFitness();
  const std::size_t k = std::min(pop.size(), std::max<std::size_t>(5, pop.size() / 10));
  c->population.assign(pop.begin(), pop.begin() + static_cast<std::ptrdiff_t>(k));
  c->population_fitness.assign(fit.begin(), fit.begin() + static_cast<std::ptrdiff_t>(k));
}

// The search's result as a candidate; refined (on the exact labels) when refinement is on, and the
// refinement kept unless it loses more than refine.fitness_tolerance of fitness.
Candidate finish(SearchContext& ctx, const GeneticSearch::Result& r, const StereoLabels& exact, double* refine_ms)
{
  Candidate c;
  c.pose = r.best;
  c.fitness = r.fitness;
  c.counts = r.counts;
  keepPopulation(ctx.ga, &c);
  if (!ctx.params.refine.enabled)
  {
    return c;
  }
  const auto t1 = Clock::now();
  const LabelImage labels[2] = {exact.left, exact.right};
  const RefineResult rr = refineByCentroids(ctx.setup, labels, r.best, ctx.params.refine);
  if (rr.ok)
  {
    const StereoCounts counts = ctx.scorer.score(exact, rr.pose);
    const double f = fitnessFromCounts(counts);
    if (f >= r.fitness - ctx.params.refine.fitness_tolerance)
    {
      c.pose = rr.pose;
      c.fitness = f;
      c.counts = counts;
      c.refined = true;
      c.spheres_kept = rr.spheres_kept;
    }
  }
  *refine_ms += msSince(t1);
  return c;
}
}  // namespace

StereoLabels::StereoLabels(LabelImage l, LabelImage r) : left(std::move(l)), right(std::move(r)), id(nextLabelsId()) {}

std::vector<StereoLabels> buildLabelPyramid(const StereoLabels& exact, const std::vector<int>& dilation_px, int colors)
{
  std::vector<StereoLabels> levels;
  for (std::size_t level = 0; level + 1 < dilation_px.size(); ++level)
  {
    const int d = dilation_px[level];
    levels.emplace_back(dilateLabels(exact.left, d, colors), dilateLabels(exact.right, d, colors));
  }
  levels.push_back(exact);
  return levels;
}

void LabelledScorer::use(const StereoLabels& labels)
{
  if (labels.id == 0 || labels.id != current_)
  {
    backend_.upload(labels.left, labels.right);
    current_ = labels.id;
  }
}

StereoCounts LabelledScorer::score(const StereoLabels& labels, const Pose& pose)
{
  use(labels);
  backend_.evaluate({pose}, counts_);
  return counts_[0];
}

SearchSpace coldSearchSpace(const EstimatorParams& params, const StereoRig& rig)
{
  const CameraCalibration& c = rig.camera(0);
  SearchSpace s;
  s.mode = params.search_mode;
  if (s.mode == SearchSpace::Mode::Frustum)
  {
    // Normalized image coordinates of the left image's border: every position decodes into view.
    // (Raw input: the pinhole K's frustum; the lens bends the border by a few per cent, which the box allows.)
    s.lo[0] = (-0.5 - rig.cx(0)) / rig.fx(0);
    s.hi[0] = (c.width - 0.5 - rig.cx(0)) / rig.fx(0);
    s.lo[1] = (-0.5 - rig.cy(0)) / rig.fy(0);
    s.hi[1] = (c.height - 0.5 - rig.cy(0)) / rig.fy(0);
  }
  else
  {
    s.lo[0] = params.x_min;
    s.hi[0] = params.x_max;
    s.lo[1] = params.y_min;
    s.hi[1] = params.y_max;
  }
  s.lo[2] = params.z_min;
  s.hi[2] = params.z_max;
  for (int i = 3; i < 6; ++i)
  {
    s.lo[i] = -params.n_max;
    s.hi[i] = params.n_max;
  }
  return s;
}

double fitnessBound(const EvaluationSetup& setup, const StereoLabels& labels)
{
  const int points = setup.pointsPerCamera();
  if (points <= 0)
  {
    return 0.0;
  }
  double bound = 0.0;
  for (const LabelImage* l : {&labels.left, &labels.right})
  {
    std::uint8_t present = 0;  // the colour bits found anywhere in the image
    for (int y = 0; y < l->bits.rows; ++y)
    {
      const std::uint8_t* row = l->bits.ptr<std::uint8_t>(y);
      std::uint8_t acc = 0;
      for (int x = 0; x < l->bits.cols; ++x)
      {
        acc |= row[x];
      }
      present |= acc;
    }
    int reachable = 0;
    for (const auto& sp : setup.spheres)
    {
      reachable += (present & sp.color_bit) ? static_cast<int>(setup.inner_offsets.size()) : 0;
    }
    bound += 0.5 * static_cast<double>(reachable) / points;
  }
  return bound;
}

SearchResult coldSearch(SearchContext& ctx, const std::vector<StereoLabels>& pyramid, const SearchSpace& space)
{
  const GaParams& ga = ctx.params.ga;
  const int levels = static_cast<int>(pyramid.size());
  SearchResult out;
  for (int attempt = 0; attempt <= ga.max_restarts; ++attempt)
  {
    GeneticSearch::Result r;
    for (int level = 0; level < levels; ++level)
    {
      const int g =
          level + 1 < levels ? ga.generations / levels : ga.generations - (levels - 1) * (ga.generations / levels);
      ctx.scorer.use(pyramid[level]);
      const std::vector<Pose> carried = level > 0 ? ctx.ga.population() : std::vector<Pose>();
      r = ctx.ga.run(space, g, level > 0 ? &carried : nullptr, ga.stop_fitness);
      out.generations += r.generations;
    }
    const Candidate c = finish(ctx, r, pyramid.back(), &out.refine_ms);
    if (attempt == 0 || c.fitness > out.best.fitness)
    {
      out.best = c;
    }
    if (out.best.fitness >= ga.stop_fitness)
    {
      break;
    }
    // Restarts cannot make a frame valid when the colours in view cannot reach min_fitness at any pose: a frame
    // without the marker then costs one attempt. Checked only once a restart is due, so frames found at the
    // first attempt never pay for it.
    if (attempt == 0 && fitnessBound(ctx.setup, pyramid.back()) < ctx.params.min_fitness)
    {
      break;
    }
  }
  return out;
}

SearchResult trackingSearch(SearchContext& ctx, const StereoLabels& labels, const Pose& last)
{
  SearchSpace s;
  s.mode = SearchSpace::Mode::Box;
  const Eigen::Vector3d n = Pose::vectorPart(last.q);
  const double w = ctx.params.tracking.position_window_m;
  const double rw = ctx.params.tracking.rotation_window;
  for (int i = 0; i < 3; ++i)
  {
    s.lo[i] = last.t[i] - w;
    s.hi[i] = last.t[i] + w;
    s.lo[i + 3] = std::max(-1.0, n[i] - rw);
    s.hi[i + 3] = std::min(1.0, n[i] + rw);
  }
  ctx.scorer.use(labels);
  std::vector<Pose> seeds;
  seeds.push_back(last);
  seeds.insert(seeds.end(), ctx.ga.population().begin(), ctx.ga.population().end());
  const GeneticSearch::Result r = ctx.ga.run(s, ctx.params.tracking.generations, &seeds);
  SearchResult out;
  out.generations = r.generations;
  out.best = finish(ctx, r, labels, &out.refine_ms);
  return out;
}

}  // namespace stereo_ga_pose
