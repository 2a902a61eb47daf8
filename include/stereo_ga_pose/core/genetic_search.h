// The paper's genetic algorithm: binary-coded genes (x, y, z, n1, n2, n3) over a search space, elitism,
// gene crossover from high-fitness parents, bit mutation. Deterministic for a given seed and call order.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "stereo_ga_pose/core/fitness_backend.h"
#include "stereo_ga_pose/core/pose.h"

namespace stereo_ga_pose
{
struct GaParams
{
  int population = 100;
  int generations = 60;
  int elite = 2;
  int bits_per_gene = 14;
  double crossover_rate = 0.8;   // chance that a child takes genes from a second parent
  double mutation_rate = 0.02;   // chance per bit of a child's genome to flip
  double random_fraction = 0.1;  // share of each generation replaced by random individuals (cold search)
  /// Chance that a child is made by turning its parent about one of the anchors (the model's sphere
  /// centres) instead of by crossover and bit mutation. A pose that matches one sphere but not the rest
  /// keeps that sphere in place and explores the orientation around it: without this move the search
  /// stalls on one- and two-sphere plateaus (see README, "Search").
  double anchor_rate = 0.5;
  double anchor_max_angle_deg = 45.0;
  /// A run ends early once the best fitness reaches this (0.5 is a perfect match; > 0.5 never stops).
  double stop_fitness = 0.47;
  /// Cold searches that end below stop_fitness start again from a fresh random population (the search
  /// either locks on or stalls on a plateau, so a new draw beats more generations); the best run wins.
  int max_restarts = 6;
  std::uint64_t seed = 1;

  /// The paper's settings: 40 individuals, 50 generations.
  static GaParams paperPreset();
  /// Throws ConfigError naming the offending field.
  void validate(const std::string& source) const;
};

/// Ranges of the six genes. In Frustum mode the first two genes are x/z and y/z (normalized image
/// coordinates of the left camera), so every decoded position is in view whatever its depth; in Box mode
/// they are x and y in metres. Genes 3..5 are the quaternion's vector part, each in [-1, 1] at most.
struct SearchSpace
{
  enum class Mode
  {
    Box,
    Frustum
  };
  Mode mode = Mode::Frustum;
  std::array<double, 6> lo{-0.5, -0.4, 0.3, -1.0, -1.0, -1.0};
  std::array<double, 6> hi{0.5, 0.4, 1.5, 1.0, 1.0, 1.0};

  Pose decode(const std::array<double, 6>& genes) const;
  /// The gene values of `pose` in this space, clamped into it.
  std::array<double, 6> encode(const Pose& pose) const;
};

class GeneticSearch
{
 public:
  struct Result
  {
    Pose best;
    double fitness = -1.0;
    StereoCounts counts;
    int generations = 0;
    std::vector<double> best_per_generation;
    std::vector<Pose> best_pose_per_generation;  // [0]: the initial population's best
  };

  GeneticSearch(const GaParams& params, FitnessBackend& backend);

  /// Object-frame points the anchored turn may pivot about (usually the sphere centres).
  void setAnchors(const std::vector<Eigen::Vector3d>& anchors) { anchors_ = anchors; }

  /// Restarts the random stream from the seed (a fresh estimator and a reset one behave alike).
  void reset();

  /// Runs `generations` generations. With `seeds`, the initial population starts from those poses
  /// (re-encoded into `space`) and is topped up randomly; otherwise it is random.
  Result run(const SearchSpace& space, int generations, const std::vector<Pose>* seeds = nullptr,
             double stop_fitness = 2.0);

  /// The final population of the last run, best first.
  const std::vector<Pose>& population() const { return sorted_poses_; }
  const std::vector<double>& populationFitness() const { return sorted_fitness_; }

 private:
  using Genome = std::array<std::uint32_t, 6>;
  Pose decode(const SearchSpace& space, const Genome& g) const;
  Genome encode(const SearchSpace& space, const Pose& p) const;
  Genome randomGenome(const SearchSpace& space);
  double uniform();
  std::uint32_t below(std::uint32_t n);
  void evaluate(const SearchSpace& space, const std::vector<Genome>& genomes, std::size_t first,
                std::vector<double>& fitness, std::vector<StereoCounts>& counts);

  GaParams params_;
  FitnessBackend& backend_;
  std::mt19937_64 rng_;
  std::uint32_t gene_max_ = 0;
  std::vector<Eigen::Vector3d> anchors_;
  std::vector<Pose> scratch_poses_;
  std::vector<StereoCounts> scratch_counts_;
  std::vector<Pose> sorted_poses_;
  std::vector<double> sorted_fitness_;
};

}  // namespace stereo_ga_pose
