#include "stereo_ga_pose/core/genetic_search.h"

#include <algorithm>
#include <cmath>
#include <numeric>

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

GeneticSearch::GeneticSearch(const GaParams& params, FitnessBackend& backend) : params_(params), backend_(backend)
{
  gene_max_ = (1u << params_.bits_per_gene) - 1u;
  reset();
}

void GeneticSearch::reset() { rng_.seed(params_.seed); }

double GeneticSearch::uniform() { return static_cast<double>(rng_() >> 11) * (1.0 / 9007199254740992.0); }

std::uint32_t GeneticSearch::below(std::uint32_t n) { return static_cast<std::uint32_t>(uniform() * n); }

GeneticSearch::Genome GeneticSearch::randomGenome(const SearchSpace& space)
{
  Genome g;
  for (auto& v : g)
  {
    v = static_cast<std::uint32_t>(rng_()) & gene_max_;
  }
  // Half of the cube [-1, 1]^3 lies outside the unit ball and would decode to 180-degree turns (w = 0):
  // draw the orientation genes again (a bounded number of times) until |n| <= 1.
  for (int attempt = 0; attempt < 16; ++attempt)
  {
    double n2 = 0.0;
    for (int i = 3; i < 6; ++i)
    {
      const double v = space.lo[i] + (space.hi[i] - space.lo[i]) * static_cast<double>(g[i]) / gene_max_;
      n2 += v * v;
    }
    if (n2 <= 1.0)
    {
      break;
    }
    for (int i = 3; i < 6; ++i)
    {
      g[i] = static_cast<std::uint32_t>(rng_()) & gene_max_;
    }
  }
  return g;
}

Pose GeneticSearch::decode(const SearchSpace& space, const Genome& g) const
{
  std::array<double, 6> v;
  for (int i = 0; i < 6; ++i)
  {
    v[i] = space.lo[i] + (space.hi[i] - space.lo[i]) * static_cast<double>(g[i]) / static_cast<double>(gene_max_);
  }
  return space.decode(v);
}

GeneticSearch::Genome GeneticSearch::encode(const SearchSpace& space, const Pose& p) const
{
  const std::array<double, 6> v = space.encode(p);
  Genome g;
  for (int i = 0; i < 6; ++i)
  {
    const double span = space.hi[i] - space.lo[i];
    const double f = span > 0.0 ? (v[i] - space.lo[i]) / span : 0.0;
    g[i] = static_cast<std::uint32_t>(std::lround(f * gene_max_));
  }
  return g;
}

void GeneticSearch::evaluate(const SearchSpace& space, const std::vector<Genome>& genomes, std::size_t first,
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

GeneticSearch::Result GeneticSearch::run(const SearchSpace& space, int generations, const std::vector<Pose>* seeds,
                                         double stop_fitness)
{
  const std::size_t n = static_cast<std::size_t>(params_.population);
  std::vector<Genome> pop(n), next(n);
  std::size_t seeded = 0;
  if (seeds)
  {
    for (; seeded < n && seeded < seeds->size(); ++seeded)
    {
      pop[seeded] = encode(space, (*seeds)[seeded]);
    }
  }
  for (std::size_t i = seeded; i < n; ++i)
  {
    pop[i] = randomGenome(space);
  }
  std::vector<double> fit(n), next_fit(n);
  std::vector<StereoCounts> counts(n), next_counts(n);
  evaluate(space, pop, 0, fit, counts);

  Result result;
  std::vector<std::size_t> order(n);
  const auto sortPopulation = [&]()
  {
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return fit[a] > fit[b]; });
  };
  sortPopulation();
  result.best_per_generation.push_back(fit[order[0]]);
  result.best_pose_per_generation.push_back(decode(space, pop[order[0]]));

  const std::size_t elite = static_cast<std::size_t>(params_.elite);
  const std::size_t immigrants = static_cast<std::size_t>(params_.random_fraction * static_cast<double>(n));
  const std::uint32_t parents = static_cast<std::uint32_t>(std::max<std::size_t>(2, n / 2));
  const int total_bits = 6 * params_.bits_per_gene;
  const double log_keep = std::log1p(-std::min(params_.mutation_rate, 1.0 - 1e-12));
  const auto nextFlip = [&]() -> int
  {
    if (params_.mutation_rate <= 0.0)
    {
      return total_bits;
    }
    const double gap = std::floor(std::log1p(-uniform()) / log_keep);
    return gap < total_bits ? static_cast<int>(gap) : total_bits;
  };
  for (int gen = 0; gen < generations && fit[order[0]] < stop_fitness; ++gen)
  {
    for (std::size_t i = 0; i < elite; ++i)
    {
      next[i] = pop[order[i]];
      next_fit[i] = fit[order[i]];
      next_counts[i] = counts[order[i]];
    }
    for (std::size_t i = elite; i < n; ++i)
    {
      if (i >= n - immigrants)
      {
        next[i] = randomGenome(space);  // fresh genes keep the cold search exploring
        continue;
      }
      // Genes of high-fitness individuals (the better half) replace the low-fitness ones.
      Genome child = pop[order[below(parents)]];
      if (!anchors_.empty() && uniform() < params_.anchor_rate)
      {
        Pose p = decode(space, child);
        const Eigen::Vector3d pivot = p.apply(anchors_[below(static_cast<std::uint32_t>(anchors_.size()))]);
        Eigen::Vector3d axis(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
        axis = axis.norm() > 1e-9 ? axis.normalized() : Eigen::Vector3d::UnitZ();
        const Eigen::Quaterniond turn(Eigen::AngleAxisd(uniform() * params_.anchor_max_angle_deg * M_PI / 180.0, axis));
        p.q = (turn * p.q).normalized();
        p.t = pivot + turn * (p.t - pivot);
        next[i] = encode(space, p);
        continue;
      }
      if (uniform() < params_.crossover_rate)
      {
        const Genome& other = pop[order[below(parents)]];
        for (int g = 0; g < 6; ++g)
        {
          if (rng_() & 1u)
          {
            child[g] = other[g];
          }
        }
      }
      // Each bit flips with probability mutation_rate, independently: drawn as geometric gaps between flips
      // (the same distribution as one draw per bit, at about two draws per child instead of 84).
      for (int pos = nextFlip(); pos < total_bits; pos += 1 + nextFlip())
      {
        child[pos / params_.bits_per_gene] ^= 1u << (pos % params_.bits_per_gene);
      }
      next[i] = child;
    }
    pop.swap(next);
    fit.swap(next_fit);
    counts.swap(next_counts);
    evaluate(space, pop, elite, fit, counts);
    sortPopulation();
    result.best_per_generation.push_back(fit[order[0]]);
    result.best_pose_per_generation.push_back(decode(space, pop[order[0]]));
    ++result.generations;
  }

  sorted_poses_.resize(n);
  sorted_fitness_.resize(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    sorted_poses_[i] = decode(space, pop[order[i]]);
    sorted_fitness_[i] = fit[order[i]];
  }
  result.best = sorted_poses_[0];
  result.fitness = fit[order[0]];
  result.counts = counts[order[0]];
  return result;
}

}  // namespace stereo_ga_pose
