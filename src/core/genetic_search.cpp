#include "stereo_ga_pose/core/genetic_search.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "sgp_ga.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/param_schema.h"

namespace stereo_ga_pose
{
GaParams GaParams::paperPreset()
{
  GaParams p;
  p.population = 40;
  p.generations = 50;
  p.elite = 2;
  p.bits_per_gene = 10;
  p.crossover_rate = 0.8;
  p.mutation_rate = 0.02;
  p.random_fraction = 0.0;
  p.anchor_rate = 0.0;
  p.stop_fitness = 2.0;
  p.max_restarts = 0;
  p.agreement_m = 0.0;
  p.max_frame_ms = 0.0;  // the paper's 50 generations, whatever they cost
  return p;
}

void GaParams::validate(const std::string& src) const
{
  // The ranges live in the parameter schema (one source for the loader, the docs and the reconfigure check).
  EstimatorParams p;
  p.ga = *this;
  checkSchemaBounds(p, src, "ga.");
  if (elite >= population)
  {
    throw ConfigError(src + ": field 'ga.elite' must be below ga.population, got " + std::to_string(elite));
  }
}

Pose SearchSpace::decode(const std::array<double, 6>& g) const
{
  Pose p;
  const double z = g[2];
  if (mode == Mode::Frustum)
  {
    p.t = Eigen::Vector3d(g[0] * z, g[1] * z, z);
  }
  else
  {
    p.t = Eigen::Vector3d(g[0], g[1], z);
  }
  p.q = Pose::quaternionFromVectorPart(Eigen::Vector3d(g[3], g[4], g[5]));
  return p;
}

std::array<double, 6> SearchSpace::encode(const Pose& pose) const
{
  const Eigen::Vector3d n = Pose::vectorPart(pose.q);
  std::array<double, 6> g{pose.t.x(), pose.t.y(), pose.t.z(), n.x(), n.y(), n.z()};
  if (mode == Mode::Frustum && pose.t.z() > 0.0)
  {
    g[0] = pose.t.x() / pose.t.z();
    g[1] = pose.t.y() / pose.t.z();
  }
  for (int i = 0; i < 6; ++i)
  {
    g[i] = std::min(hi[i], std::max(lo[i], g[i]));
  }
  return g;
}

PackedSpace packSpace(const SearchSpace& space)
{
  static_assert(std::tuple_size<PackedSpace>::value == SGP_SPACE_SIZE, "PackedSpace is kernel/sgp_ga.h's space");
  PackedSpace p{};
  for (int i = 0; i < 6; ++i)
  {
    p[SGP_SPACE_LO + i] = space.lo[i];
    p[SGP_SPACE_HI + i] = space.hi[i];
  }
  p[SGP_SPACE_FRUSTUM] = space.mode == SearchSpace::Mode::Frustum ? 1.0 : 0.0;
  return p;
}

GeneticSearch::GeneticSearch(const GaParams& params, FitnessBackend& backend) : params_(params), backend_(backend)
{
  gene_max_ = (1u << params_.bits_per_gene) - 1u;
  pack();
}

void GeneticSearch::setAnchors(const std::vector<Eigen::Vector3d>& anchors)
{
  anchors_ = anchors;
  pack();
}

void GeneticSearch::pack()
{
  const std::uint32_t n = static_cast<std::uint32_t>(params_.population);
  const int total_bits = 6 * params_.bits_per_gene;
  gu_.assign(SGP_GU_SIZE, 0u);
  gu_[SGP_GU_POPULATION] = n;
  gu_[SGP_GU_ELITE] = static_cast<std::uint32_t>(params_.elite);
  gu_[SGP_GU_BITS] = static_cast<std::uint32_t>(params_.bits_per_gene);
  gu_[SGP_GU_TOTAL_BITS] = static_cast<std::uint32_t>(total_bits);
  gu_[SGP_GU_IMMIGRANTS] = static_cast<std::uint32_t>(params_.random_fraction * static_cast<double>(n));
  gu_[SGP_GU_PARENTS] = std::max<std::uint32_t>(2u, n / 2u);
  gu_[SGP_GU_NUM_ANCHORS] = static_cast<std::uint32_t>(anchors_.size());
  gu_[SGP_GU_MUTATE] = params_.mutation_rate > 0.0 ? 1u : 0u;
  gu_[SGP_GU_KEY0] = static_cast<std::uint32_t>(params_.seed);
  gu_[SGP_GU_KEY1] = static_cast<std::uint32_t>(params_.seed >> 32);
  gu_[SGP_GU_GENE_MAX] = gene_max_;
  // Thresholds of the gaps between flipped bits: P(gap >= k) = (1 - p)^k, as 32-bit fixed point. The only
  // transcendental of the GA, computed here once, so every backend draws the same gaps from the same table.
  const double keep = 1.0 - std::min(std::max(params_.mutation_rate, 0.0), 1.0);
  for (int k = 1; k <= total_bits; ++k)
  {
    const double t = std::floor(std::pow(keep, k) * 4294967296.0);
    gu_[SGP_GU_FLIP + k] = t >= 4294967295.0 ? 0xFFFFFFFFu : static_cast<std::uint32_t>(t);
  }
  gd_.assign(SGP_GD_ANCHORS + 3 * anchors_.size(), 0.0);
  gd_[SGP_GD_CROSSOVER] = params_.crossover_rate;
  gd_[SGP_GD_ANCHOR_RATE] = params_.anchor_rate;
  gd_[SGP_GD_ANCHOR_TAN] = std::tan(params_.anchor_max_angle_deg * M_PI / 360.0);
  for (std::size_t i = 0; i < anchors_.size(); ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      gd_[SGP_GD_ANCHORS + 3 * i + c] = anchors_[i][c];
    }
  }
}

Pose GeneticSearch::decode(const PackedSpace& space, const Genome& g) const
{
  double t[3], q[4];
  sgp_decode(space.data(), g.data(), gene_max_, t, q);
  Pose p;
  p.t = Eigen::Vector3d(t[0], t[1], t[2]);
  p.q = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  return p;
}

Genome GeneticSearch::encode(const PackedSpace& space, const Pose& p) const
{
  const double t[3] = {p.t.x(), p.t.y(), p.t.z()};
  const double q[4] = {p.q.w(), p.q.x(), p.q.y(), p.q.z()};
  Genome g;
  sgp_encode(space.data(), t, q, gene_max_, g.data());
  return g;
}

void GeneticSearch::evaluate(const PackedSpace& space, const std::vector<Genome>& genomes, std::size_t first,
                             std::vector<double>& fitness, std::vector<StereoCounts>& counts)
{
  scratch_poses_.resize(genomes.size() - first);
  for (std::size_t i = first; i < genomes.size(); ++i)
  {
    scratch_poses_[i - first] = decode(space, genomes[i]);
  }
  backend_.evaluate(scratch_poses_, scratch_counts_);
  for (std::size_t i = first; i < genomes.size(); ++i)
  {
    counts[i] = scratch_counts_[i - first];
    fitness[i] = fitnessFromCounts(counts[i]);
  }
}

GaLevelOutcome GeneticSearch::runLevel(const GaLevelRequest& level, const std::vector<Genome>& start,
                                       const std::function<bool()>& out_of_time, bool* cut)
{
  const std::uint32_t* gu = gu_.data();
  const double* gd = gd_.data();
  const double* space = level.space.data();
  const std::size_t n = static_cast<std::size_t>(params_.population);
  const std::uint32_t key0 = gu[SGP_GU_KEY0], key1 = gu[SGP_GU_KEY1];
  std::vector<Genome> pop(n), next(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (i < start.size())
    {
      pop[i] = start[i];
      continue;
    }
    sgp_rng r;
    sgp_rng_init(&r, key0, key1, level.run, 0u, static_cast<std::uint32_t>(i));
    sgp_random_genome(&r, space, gene_max_, pop[i].data());
  }
  std::vector<double> fit(n), next_fit(n);
  std::vector<StereoCounts> counts(n), next_counts(n);
  evaluate(level.space, pop, 0, fit, counts);

  std::vector<std::size_t> order(n);
  const auto sortPopulation = [&]()
  {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) {
                return sgp_ranks_before(fit[a], static_cast<std::uint32_t>(a), fit[b], static_cast<std::uint32_t>(b)) !=
                       0;
              });
  };
  GaLevelOutcome out;
  const auto record = [&]()
  {
    out.best_fitness.push_back(fit[order[0]]);
    out.best_genome.push_back(pop[order[0]]);
  };
  sortPopulation();
  record();

  const std::size_t elite = gu[SGP_GU_ELITE];
  const std::size_t immigrants = gu[SGP_GU_IMMIGRANTS];
  for (int gen = 1; gen <= level.generations && fit[order[0]] < level.stop_fitness; ++gen)
  {
    if (out_of_time && out_of_time())
    {
      *cut = true;
      break;
    }
    for (std::size_t i = 0; i < elite; ++i)
    {
      next[i] = pop[order[i]];
      next_fit[i] = fit[order[i]];
      next_counts[i] = counts[order[i]];
    }
    for (std::size_t i = elite; i < n; ++i)
    {
      sgp_rng r;
      sgp_rng_init(&r, key0, key1, level.run, static_cast<std::uint32_t>(gen), static_cast<std::uint32_t>(i));
      if (i >= n - immigrants)
      {
        sgp_random_genome(&r, space, gene_max_, next[i].data());  // fresh genes keep the cold search exploring
        continue;
      }
      // Genes of high-fitness individuals (the better half) replace the low-fitness ones.
      const sgp_child_plan plan = sgp_plan_child(&r, gu, gd);
      next[i] = pop[order[plan.parent]];
      sgp_make_child(&r, &plan, gu, gd, space, next[i].data(), pop[order[plan.other]].data());
    }
    pop.swap(next);
    fit.swap(next_fit);
    counts.swap(next_counts);
    evaluate(level.space, pop, elite, fit, counts);
    sortPopulation();
    record();
    ++out.generations;
  }
  sorted_genomes_.resize(n);
  sorted_fitness_.resize(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    sorted_genomes_[i] = pop[order[i]];
    sorted_fitness_[i] = fit[order[i]];
  }
  best_counts_ = counts[order[0]];
  return out;
}

GaOutcome GeneticSearch::runOnHost(const GaRequest& request,
                                   const std::function<void(const GaLevelRequest&)>& use_labels)
{
  GaOutcome out;
  for (std::size_t l = 0; l < request.levels.size() && (l == 0 || !out.cut); ++l)
  {
    use_labels(request.levels[l]);
    const std::vector<Genome> start = l == 0 ? request.seeds : sorted_genomes_;
    out.levels.push_back(runLevel(request.levels[l], start, request.out_of_time, &out.cut));
  }
  out.population = sorted_genomes_;
  out.fitness = sorted_fitness_;
  out.best_counts = best_counts_;
  if (!request.levels.empty())
  {
    decodePopulation(request.levels.back().space);
  }
  return out;
}

void GeneticSearch::adopt(const PackedSpace& space, const GaOutcome& outcome)
{
  sorted_genomes_ = outcome.population;
  sorted_fitness_ = outcome.fitness;
  best_counts_ = outcome.best_counts;
  decodePopulation(space);
}

void GeneticSearch::carry(std::vector<Pose> poses, std::vector<double> fitness)
{
  sorted_genomes_.clear();  // no run's genomes: the poses are all there is
  sorted_poses_ = std::move(poses);
  sorted_fitness_ = std::move(fitness);
  sorted_fitness_.resize(sorted_poses_.size(), -1.0);
}

void GeneticSearch::decodePopulation(const PackedSpace& space)
{
  sorted_poses_.resize(sorted_genomes_.size());
  for (std::size_t i = 0; i < sorted_genomes_.size(); ++i)
  {
    sorted_poses_[i] = decode(space, sorted_genomes_[i]);
  }
}

GeneticSearch::Result GeneticSearch::run(const SearchSpace& space, int generations, const std::vector<Pose>* seeds,
                                         double stop_fitness)
{
  GaLevelRequest level;
  level.space = packSpace(space);
  level.generations = generations;
  level.stop_fitness = stop_fitness;
  level.run = run_++;
  const std::size_t n = static_cast<std::size_t>(params_.population);
  std::vector<Genome> start;
  if (seeds)
  {
    for (std::size_t i = 0; i < n && i < seeds->size(); ++i)
    {
      start.push_back(encode(level.space, (*seeds)[i]));
    }
  }
  const GaLevelOutcome o = runLevel(level, start);
  decodePopulation(level.space);
  Result r;
  r.best = sorted_poses_[0];
  r.fitness = sorted_fitness_[0];
  r.counts = best_counts_;
  r.generations = o.generations;
  r.best_per_generation = o.best_fitness;
  for (const Genome& g : o.best_genome)
  {
    r.best_pose_per_generation.push_back(decode(level.space, g));
  }
  return r;
}

}  // namespace stereo_ga_pose
