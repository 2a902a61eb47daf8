// The paper's genetic algorithm: binary-coded genes (x, y, z, n1, n2, n3) over a search space, elitism,
// gene crossover from high-fitness parents, bit mutation. Deterministic for a given seed and call order, and the
// same on every backend (kernel/sgp_ga.h).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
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
  /// stalls on one- and two-sphere plateaus (docs/method.md, "Search").
  double anchor_rate = 0.5;
  double anchor_max_angle_deg = 45.0;
  /// A run ends early once the best fitness reaches this (0.5 is a perfect match; > 0.5 never stops).
  double stop_fitness = 0.47;
  /// Cold searches that end below stop_fitness start again from a fresh random population (the search
  /// either locks on or stalls on a plateau, so a new draw beats more generations); the best run wins.
  int max_restarts = 6;
  /// A cold search also stops once a restart lands on the best earlier attempt's pose again: every sphere
  /// centre within this distance (metres), with fitness at min_fitness or above. Two independent runs that
  /// agree have found the frame's optimum even when it stays below stop_fitness (shading, a ball at the
  /// border); 0: never.
  double agreement_m = 0.003;
  /// Wall-clock budget of one frame's search, from the start of classification (0: none). A cold search starts
  /// no further attempt that its longest attempt so far says would end past it (the first attempt always
  /// runs). Makes the pose depend on the machine's speed when it cuts a search short: set 0 where runs must
  /// repeat to the bit (tests comparing backends or runs).
  double max_frame_ms = 15.0;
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

/// The search space in the layout of kernel/sgp_ga.h.
PackedSpace packSpace(const SearchSpace& space);

/// The paper's GA. Its random numbers come from a counter-based generator (Philox4x32-10) keyed by the seed,
/// the run, the generation and the individual, and its operators are the plain C of kernel/sgp_ga.h, so the
/// device GAs breed the same populations to the bit (FitnessBackend::runGeneticSearch).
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
  void setAnchors(const std::vector<Eigen::Vector3d>& anchors);

  /// Restarts the random stream (the run counter) from the seed: a fresh estimator and a reset one behave alike.
  void reset() { run_ = 0; }

  /// Runs `generations` generations on the backend's current labels. With `seeds`, the initial population
  /// starts from those poses (encoded into `space`) and is topped up randomly; otherwise it is random.
  /// (The searches of a frame go through runOnHost or a device GA, which carry the population by levels.)
  Result run(const SearchSpace& space, int generations, const std::vector<Pose>* seeds = nullptr,
             double stop_fitness = 2.0);

  /// A whole request, level after level with the population carried, on the host (`use_labels` makes a
  /// level's labels the backend's current ones). What a device GA does, operation for operation.
  GaOutcome runOnHost(const GaRequest& request, const std::function<void(const GaLevelRequest&)>& use_labels);

  /// The next run counters, for a request a device runs; `adopt` then takes its outcome as this search's.
  std::uint32_t reserveRuns(std::uint32_t n)
  {
    const std::uint32_t first = run_;
    run_ += n;
    return first;
  }
  void adopt(const PackedSpace& space, const GaOutcome& outcome);

  /// Makes `poses` (best first, with their fitness) the final population, as if a run had ended there: a search
  /// that ended without the GA (search.seed_stop) hands the next tracked frame its pose this way, never the
  /// population of an earlier frame.
  void carry(std::vector<Pose> poses, std::vector<double> fitness);

  /// The final population of the last run, best first.
  const std::vector<Pose>& population() const { return sorted_poses_; }
  const std::vector<double>& populationFitness() const { return sorted_fitness_; }

  Pose decode(const PackedSpace& space, const Genome& g) const;
  Genome encode(const PackedSpace& space, const Pose& p) const;
  /// The packed configuration (kernel/sgp_ga.h) a device GA is given.
  const std::vector<std::uint32_t>& packedIntegers() const { return gu_; }
  const std::vector<double>& packedReals() const { return gd_; }

 private:
  /// `out_of_time` (may be null) is asked before each generation; true ends the level there (`*cut` set).
  GaLevelOutcome runLevel(const GaLevelRequest& level, const std::vector<Genome>& start,
                          const std::function<bool()>& out_of_time = nullptr, bool* cut = nullptr);
  void evaluate(const PackedSpace& space, const std::vector<Genome>& genomes, std::size_t first,
                std::vector<double>& fitness, std::vector<StereoCounts>& counts);
  void pack();
  /// The decoded poses of the final population (what population() returns), in the last level's space.
  void decodePopulation(const PackedSpace& space);

  GaParams params_;
  FitnessBackend& backend_;
  std::uint32_t run_ = 0;
  std::uint32_t gene_max_ = 0;
  std::vector<Eigen::Vector3d> anchors_;
  std::vector<std::uint32_t> gu_;
  std::vector<double> gd_;
  std::vector<Pose> scratch_poses_;
  std::vector<StereoCounts> scratch_counts_;
  std::vector<Genome> sorted_genomes_;
  std::vector<Pose> sorted_poses_;
  std::vector<double> sorted_fitness_;
  StereoCounts best_counts_;
};

}  // namespace stereo_ga_pose
