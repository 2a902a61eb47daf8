// The two searches of a frame, with the label images they score on passed in, never left on a backend for
// someone else: the cold search (coarse-to-fine levels, restarts) and the tracking search (a box around the
// last pose). Each returns its winning candidate, refined when refinement is on and keeps the fitness.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "stereo_ga_pose/core/estimator_params.h"
#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/fitness_backend.h"
#include "stereo_ga_pose/core/genetic_search.h"
#include "stereo_ga_pose/core/refinement.h"
#include "stereo_ga_pose/core/stereo_frame.h"

namespace stereo_ga_pose
{
/// A frame's budget as the label pyramid reads it: the frame's clock (ms since it began) and its end; none when
/// `max_ms` is 0 or there is no clock.
struct PyramidBudget
{
  std::function<double()> frame_ms;
  double max_ms = 0.0;
};

/// The levels of a cold search, coarse to fine: labels dilated by each radius of `dilation_px`, each with an
/// identity from `ids`; the last level is `exact` itself. With a `budget`, no level is begun that the longest step
/// so far (the opening is the first) says would end past it, and then no levels are returned: the GA cannot run.
std::vector<StereoLabels> buildLabelPyramid(const StereoLabels& exact, const std::vector<int>& dilation_px, int colors,
                                            LabelIds& ids, const PyramidBudget& budget = PyramidBudget());

/// A backend bound to the labels it scores: every call names its labels, uploaded only when they change.
class LabelledScorer
{
 public:
  explicit LabelledScorer(FitnessBackend& backend) : backend_(backend) {}
  /// Makes `labels` the backend's current images (one upload per change).
  void use(const StereoLabels& labels) { use(labels.left, labels.right, labels.id); }
  void use(const LabelImage& left, const LabelImage& right, std::uint64_t id);
  /// The backend made the images `id` current itself (a device GA uploads its levels).
  void assumeCurrent(std::uint64_t id) { current_ = id; }
  FitnessBackend& backend() { return backend_; }
  /// Scores one pose on `labels`.
  StereoCounts score(const StereoLabels& labels, const Pose& pose);
  /// Forget what is uploaded (after configure()).
  void invalidate() { current_ = 0; }

 private:
  FitnessBackend& backend_;
  std::uint64_t current_ = 0;
  std::vector<StereoCounts> counts_;
};

/// What one search produced: the pose it reports, and the evidence the uncertainty model reads.
struct Candidate
{
  Pose pose;
  double fitness = -1.0;
  StereoCounts counts;
  bool refined = false;
  std::vector<int> spheres_kept;                // refined: the spheres the fit used
  std::vector<SphereMeasurement> measurements;  // refined: their blobs, as the fit used them
  /// What the occlusion rule's floor (occlusion.min_fitness) reads: `fitness`, or, where the fit kept balls merged
  /// with background of their colour and every kept ball's outline is clear (evidenceSpheres), the fitness without
  /// those balls' rings (fitnessWithoutRings): a ring of the ball's own colour says nothing, its outline does.
  double evidence_fitness = -1.0;
  /// The run's final population near its best (best first) and their fitness: the search's own spread.
  std::vector<Pose> population;
  std::vector<double> population_fitness;
};

/// Why a frame's search ended.
enum class StopReason
{
  Seed,          // a colour-blob pose, refined, already explained the image (ga.seed_stop): no GA ran
  StopFitness,   // a run reached ga.stop_fitness
  Restarts,      // every cold attempt ran (ga.max_restarts + 1) without reaching it
  Agreement,     // a restart found the best earlier attempt's pose again (ga.agreement_m)
  FitnessBound,  // the colours in view cannot reach min_fitness at any pose: no restart
  NoBlobs,       // the colour blobs gave no pose (search.blob_seeds on) and the first attempt failed: no restart
  Budget,        // ga.max_frame_ms: a further attempt would have ended past the frame's budget
  Generations    // a tracked frame ran its tracking.generations
};
/// "seed", "stop_fitness", "restarts", "no_blobs", "agreement", "fitness_bound", "budget" or "generations" (the
/// `estimate` JSON's `stop`).
const char* stopReasonName(StopReason r);

struct SearchResult
{
  Candidate best;
  int generations = 0;
  int attempts = 0;         // cold: runs from a fresh population (0: stop seed); tracking: 1
  int seeds = 0;            // cold: poses from the colour blobs in the first population (search.blob_seeds)
  bool from_blobs = false;  // the best is a blob pose, refined, which the GA's first attempt did not beat
  StopReason stop = StopReason::Generations;
  double refine_ms = 0.0;
  /// The frame's budget (ga.max_frame_ms) cut a cold search short: its outline search left pieces unsearched, or
  /// a restart was due (stop Budget). A rival the whole search would have found may be missing.
  bool cut = false;
  /// The best was judged by a search step that ran to its end: the best of the GA attempts that did, the blob pose
  /// of a blob stage the budget did not cut (its outline search searched every piece it meant to) that no whole
  /// attempt beat, or one that explained the image (stop seed); tracking: always. The occlusion rule (a pose below
  /// min_fitness made valid by its fitted spheres) takes only a settled pose.
  bool settled = false;
};

/// The GA, its scorer and the refinement settings, shared by both strategies.
struct SearchContext
{
  const EvaluationSetup& setup;
  const EstimatorParams& params;
  GeneticSearch& ga;
  LabelledScorer& scorer;
  /// Milliseconds since the frame began (ga.max_frame_ms counts from there); null: no budget applies.
  std::function<double()> frame_ms;
};

/// The search space of a cold start: the left image's frustum (or the configured box) over the depth range.
SearchSpace coldSearchSpace(const EstimatorParams& params, const StereoRig& rig);

/// An upper bound of the fitness any pose can reach on these labels: only the inner points of spheres whose
/// colour appears in an image can score there. Below min_fitness, a cold search does not restart.
double fitnessBound(const EvaluationSetup& setup, const StereoLabels& labels);

/// Coarse to fine over `pyramid`, the population carried from level to level; an attempt that ends below
/// ga.stop_fitness restarts from a fresh population, the best attempt wins. With ga.max_frame_ms and
/// ctx.frame_ms, no attempt starts that would end past the budget by the longest attempt so far.
/// `make_pyramid(budget)` gives buildLabelPyramid of `frame.labels` with `budget`, called only when the GA runs;
/// where the budget leaves no time for the levels and a generation, the search ends at the best blob pose (stop
/// Budget, no attempt). Candidates are refined on `frame`. With search.seed_stop, a blob pose that explains the image
/// unrivalled ends the search first.
SearchResult coldSearch(SearchContext& ctx, const StereoFrame& frame,
                        const std::function<std::vector<StereoLabels>(const PyramidBudget&)>& make_pyramid,
                        const SearchSpace& space);

/// tracking.generations generations in a box around `last`, seeded with `last` and the carried population.
SearchResult trackingSearch(SearchContext& ctx, const StereoFrame& frame, const Pose& last);

/// Runs `request` (its levels' run counters reserved from ctx.ga) on the backend's device GA when it has one,
/// else on the host: the same outcome to the bit either way. ctx.ga then holds the final population.
GaOutcome runGeneticRequest(SearchContext& ctx, GaRequest& request);

}  // namespace stereo_ga_pose
