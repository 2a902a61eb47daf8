#include "stereo_ga_pose/core/search_strategy.h"

#include <algorithm>
#include <chrono>
#include <numeric>

#include "stereo_ga_pose/core/blob_seeds.h"
#include "stereo_ga_pose/core/refinement.h"

namespace stereo_ga_pose
{
namespace
{
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// The outcome of a request as the search's result (its best individual, decoded into the last level's space).
GeneticSearch::Result resultOf(const GeneticSearch& ga, const GaOutcome& o)
{
  GeneticSearch::Result r;
  r.best = ga.population().front();
  r.fitness = o.fitness.front();
  r.counts = o.best_counts;
  for (const GaLevelOutcome& l : o.levels)
  {
    r.generations += l.generations;
  }
  return r;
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

// The largest distance between a sphere centre placed by `a` and by `b` (metres): position and rotation in one.
double sphereDistance(const EvaluationSetup& setup, const Pose& a, const Pose& b)
{
  const Eigen::Matrix3d ra = a.rotationMatrix(), rb = b.rotationMatrix();
  double d = (a.t - b.t).norm();
  for (const auto& s : setup.spheres)
  {
    d = std::max(d, (ra * s.center + a.t - rb * s.center - b.t).norm());
  }
  return d;
}

// Candidate::evidence_fitness of a pose refined with `kept`.
double evidenceFitness(const SearchContext& ctx, const LabelImage labels[2], const Pose& pose,
                       const std::vector<SphereMeasurement>& kept, double fitness)
{
  std::vector<int> merged;
  for (const SphereMeasurement& m : kept)
  {
    if (m.merged)
    {
      merged.push_back(m.sphere);
    }
  }
  if (merged.empty() || evidenceSpheres(kept, ctx.params.occlusion.min_outline_support) < static_cast<int>(kept.size()))
  {
    return fitness;
  }
  return std::max(fitness, fitnessWithoutRings(ctx.setup, labels, pose, merged));
}

// The search's result as a candidate; refined (on the exact labels) when refinement is on, and the
// refinement kept when it is complete and valid, or loses at most refine.fitness_tolerance of fitness.
Candidate finish(SearchContext& ctx, const GeneticSearch::Result& r, const StereoFrame& frame, double* refine_ms)
{
  Candidate c;
  c.pose = r.best;
  c.fitness = r.fitness;
  c.counts = r.counts;
  c.evidence_fitness = c.fitness;
  keepPopulation(ctx.ga, &c);
  if (!ctx.params.refine.enabled)
  {
    return c;
  }
  const auto t1 = Clock::now();
  const RefineResult rr = refinePose(ctx.setup, frame, r.best, ctx.params.refine);
  if (rr.ok)
  {
    const StereoCounts counts = ctx.scorer.score(frame.labels, rr.pose);
    const double f = fitnessFromCounts(counts);
    // A complete fit (every sphere found in both images and fitted by one rigid pose within
    // refine.max_residual_m) is the image's own evidence and is kept while the fitness still calls the pose
    // valid: on shaded, compressed images the fitness is flat near its top and peaks millimetres from the
    // truth, so a tracked GA can climb above the fit's fitness without being nearer.
    const bool complete = rr.spheres_kept.size() == ctx.setup.spheres.size();
    if (f >= r.fitness - ctx.params.refine.fitness_tolerance || (complete && f >= ctx.params.min_fitness))
    {
      c.pose = rr.pose;
      c.fitness = f;
      c.counts = counts;
      c.refined = true;
      c.spheres_kept = rr.spheres_kept;
      c.measurements = rr.measurements;
      const LabelImage labels[2] = {frame.labels.left, frame.labels.right};
      c.evidence_fitness = evidenceFitness(ctx, labels, c.pose, c.measurements, f);
    }
  }
  *refine_ms += msSince(t1);
  return c;
}
}  // namespace

const char* stopReasonName(StopReason r)
{
  switch (r)
  {
    case StopReason::Seed:
      return "seed";
    case StopReason::StopFitness:
      return "stop_fitness";
    case StopReason::Restarts:
      return "restarts";
    case StopReason::Agreement:
      return "agreement";
    case StopReason::FitnessBound:
      return "fitness_bound";
    case StopReason::NoBlobs:
      return "no_blobs";
    case StopReason::Budget:
      return "budget";
    case StopReason::Generations:
      break;
  }
  return "generations";
}

std::vector<StereoLabels> buildLabelPyramid(const StereoLabels& exact, const std::vector<int>& dilation_px, int colors,
                                            LabelIds& ids, const PyramidBudget& budget)
{
  std::vector<StereoLabels> levels;
  if (dilation_px.size() > 1)
  {
    const bool budgeted = budget.max_ms > 0.0 && budget.frame_ms;
    const double t0 = budgeted ? budget.frame_ms() : 0.0;
    if (budgeted && t0 > budget.max_ms)
    {
      return {};  // spent before the opening
    }
    // The coarse levels grow the labels after an opening: isolated pixels (noise) are not grown into blobs that a
    // small, far pose could match.
    const LabelImage opened[2] = {erodeLabels3(exact.left), erodeLabels3(exact.right)};
    double now = budgeted ? budget.frame_ms() : 0.0;
    double longest_ms = now - t0;  // the longest step so far (the opening is one)
    for (std::size_t level = 0; level + 1 < dilation_px.size(); ++level)
    {
      if (budgeted && now + longest_ms > budget.max_ms)
      {
        return {};
      }
      const int d = dilation_px[level] + 1;
      levels.emplace_back(dilateLabels(opened[0], d, colors), dilateLabels(opened[1], d, colors), ids.next());
      if (budgeted)
      {
        const double before = now;
        now = budget.frame_ms();
        longest_ms = std::max(longest_ms, now - before);
      }
    }
  }
  levels.push_back(exact);
  return levels;
}

void LabelledScorer::use(const LabelImage& left, const LabelImage& right, std::uint64_t id)
{
  if (id == 0 || id != current_)
  {
    backend_.upload(left, right);
    current_ = id;
  }
}

GaOutcome runGeneticRequest(SearchContext& ctx, GaRequest& request)
{
  request.gu = &ctx.ga.packedIntegers();
  request.gd = &ctx.ga.packedReals();
  const std::uint32_t first = ctx.ga.reserveRuns(static_cast<std::uint32_t>(request.levels.size()));
  for (std::size_t l = 0; l < request.levels.size(); ++l)
  {
    request.levels[l].run = first + static_cast<std::uint32_t>(l);
  }
  GaOutcome out;
  if (!request.levels.empty() && ctx.scorer.backend().runGeneticSearch(request, &out))
  {
    ctx.ga.adopt(request.levels.back().space, out);
    ctx.scorer.assumeCurrent(request.levels.back().labels_id);
    return out;
  }
  return ctx.ga.runOnHost(request, [&](const GaLevelRequest& l) { ctx.scorer.use(*l.left, *l.right, l.labels_id); });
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

namespace
{
// The blobs' poses (core/blob_seeds.h), each brought by the reprojection fit to where its blobs say when refinement
// is on (a half-hidden ball's centroid is pulled off, so an alignment can be 20 degrees out), and the best of them
// by fitness on the exact labels as a candidate of its own: at the GA's coarse levels the seeds' fitness is one
// among many saturated ones, so the GA can lose them there.
struct BlobStart
{
  std::vector<Pose> poses;
  Candidate best;
  bool found = false;
  bool rivalled = false;  // another blob pose, far from the best, reaches min_fitness: the blobs are ambiguous
  bool cut = false;       // the frame's budget cut the outline search short: a rival may be missing
};

// Blob poses nearer than this to the best are the same hypothesis (another pairing or subset of the same blobs).
constexpr double kRivalM = 0.01;

// With refinement on, a pose it cannot fit is not valid: a fitted candidate beats an unfitted one, then fitness.
bool better(const EstimatorParams& params, bool a_refined, double a_fitness, bool b_refined, double b_fitness)
{
  if (params.refine.enabled && a_refined != b_refined)
  {
    return a_refined;
  }
  return a_fitness > b_fitness;
}

// Blob poses scored as aligned, then the best few refined (each fit costs about 0.25 ms, and the seeds of one frame
// mostly agree); the GA gets every seed, the refined ones as refined. Scored on the host with the reference (the
// counts every backend gives, bit for bit), so that a device moves nothing more per frame for them.
BlobStart judgeBlobPoses(SearchContext& ctx, const StereoFrame& frame, const LabelImage labels[2],
                         std::vector<Pose> poses, double* refine_ms)
{
  BlobStart out;
  out.poses = std::move(poses);
  if (out.poses.empty())
  {
    return out;
  }
  const auto t1 = Clock::now();
  std::vector<StereoCounts> counts;
  std::vector<double> fitness;
  for (const Pose& p : out.poses)
  {
    counts.push_back(countPose(ctx.setup, labels, p));
    fitness.push_back(fitnessFromCounts(counts.back()));
  }
  std::vector<std::size_t> order(out.poses.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return fitness[a] > fitness[b]; });
  constexpr std::size_t kRefined = 2;
  std::vector<RefineResult> fits(out.poses.size());
  std::vector<char> tried(out.poses.size(), 0);
  const auto refine = [&](std::size_t i)
  {
    tried[i] = 1;
    fits[i] = refinePose(ctx.setup, frame, out.poses[i], ctx.params.refine);
    if (fits[i].ok)
    {
      out.poses[i] = fits[i].pose;
      counts[i] = countPose(ctx.setup, labels, out.poses[i]);
      fitness[i] = fitnessFromCounts(counts[i]);
    }
    return fits[i].ok;
  };
  int refined = 0;
  for (std::size_t k = 0; k < std::min<std::size_t>(order.size(), 2 * kRefined) && ctx.params.refine.enabled &&
                          refined < static_cast<int>(kRefined);
       ++k)
  {
    refined += refine(order[k]);
  }
  std::size_t best = order[0];
  for (std::size_t i = 0; i < out.poses.size(); ++i)
  {
    if (better(ctx.params, fits[i].ok, fitness[i], fits[best].ok, fitness[best]))
    {
      best = i;
    }
  }
  Candidate& c = out.best;
  c.pose = out.poses[best];
  c.counts = counts[best];
  c.fitness = fitness[best];
  c.refined = fits[best].ok;
  c.spheres_kept = fits[best].spheres_kept;
  c.measurements = fits[best].measurements;
  c.evidence_fitness = c.refined ? evidenceFitness(ctx, labels, c.pose, c.measurements, c.fitness) : c.fitness;
  out.found = true;
  // A rival: another blob pose far from the best that is valid by fitness and, with refinement on, survives its own
  // fit (an aligned pose's centroids can sit a centimetre off; refined, a variant of the same blobs lands on the
  // best). At most kRefined more fits; past those, any valid-looking pose far off counts as a rival.
  int extra = 0;
  for (std::size_t k = 0; k < order.size() && !out.rivalled; ++k)
  {
    const std::size_t i = order[k];
    const auto far_and_valid = [&]
    { return fitness[i] >= ctx.params.min_fitness && sphereDistance(ctx.setup, out.poses[i], c.pose) > kRivalM; };
    if (i == best || !far_and_valid())
    {
      continue;
    }
    if (ctx.params.refine.enabled && !tried[i] && extra < static_cast<int>(kRefined))
    {
      ++extra;
      out.rivalled = refine(i) && far_and_valid();
      continue;
    }
    out.rivalled = !ctx.params.refine.enabled || fits[i].ok || !tried[i];
  }
  *refine_ms += msSince(t1);
  return out;
}
// What search.seed_stop makes of the best blob pose, refined. Complete (every sphere fitted in both images by one
// rigid pose), unrivalled (no other blob pose far from it reaches min_fitness) and at search.seed_stop_fitness, it
// explains the image as a GA run that reached the stop fitness would: the search ends there. Complete and
// unrivalled and valid but below it, it stands: when the GA's first attempt
// (seeded with it) ends on it again, within ga.agreement_m, the search ends there, as when a restart finds an
// earlier attempt's pose, instead of restarting until one does. Anything else (a distractor's blobs, a hidden or
// missing ball, a fit that dropped a sphere) leaves the judgement to the GA, whose first attempt starts from the blobs'
// poses.
enum class SeedVerdict
{
  None,
  Explains,
  Stands
};

SeedVerdict judgeSeed(const SearchContext& ctx, const BlobStart& blobs)
{
  const Candidate& c = blobs.best;
  if (!ctx.params.seed_stop || !blobs.found || blobs.rivalled || !c.refined ||
      c.spheres_kept.size() != ctx.setup.spheres.size())
  {
    return SeedVerdict::None;
  }
  if (c.fitness < ctx.params.min_fitness)
  {
    // Balls merged with background of their own colour (a same-hue card behind them) cost the true pose the
    // paper's fitness that its rings lose, so the GA, which ranks by it, would not end there: a complete fit whose
    // every sphere is evidence (occlusion.min_outline_support) explains the image as it is.
    const OcclusionParams& occ = ctx.params.occlusion;
    const bool merged =
        std::any_of(c.measurements.begin(), c.measurements.end(), [](const SphereMeasurement& m) { return m.merged; });
    const int n = static_cast<int>(ctx.setup.spheres.size());
    // Its evidence is weaker than the paper's fitness, so it needs the whole outline search to have found no rival.
    return merged && !blobs.cut && occ.min_spheres > 0 && c.evidence_fitness >= occ.min_fitness &&
                   evidenceSpheres(c.measurements, occ.min_outline_support) == n
               ? SeedVerdict::Explains
               : SeedVerdict::None;
  }
  return c.fitness >= ctx.params.seed_stop_fitness ? SeedVerdict::Explains : SeedVerdict::Stands;
}

// The share of the frame's budget the outline search may use. Where it runs, the balls it looks for have merged with
// background of their colour, whose rings fail the fitness at any pose: the GA's random search rarely finds them,
// the circles do (docs/accuracy.md, "Real photographs behind the marker": at half the budget, 54 of 60
// `photo_same_hue` frames at 10 ms and 57 at 15 ms; at 0.7, 58-60 and 60 at the machine's usual speed, the other
// rows unchanged).
constexpr double kOutlineBudgetShare = 0.7;

// The blob stage: the blobs' own poses first; where they lack a ball and do not explain the image, the outlines'
// circles and sweeps too (BlobSeeder), judged again. Most frames whose blobs lack a ball (merged with background of
// its colour, or grazing an edge) are explained by the other balls' pose once it is refined, at a fraction of the
// outline search's cost.
BlobStart blobStart(SearchContext& ctx, const StereoFrame& frame, double* refine_ms)
{
  BlobSeedOptions o;
  o.max_seeds = std::min(ctx.params.blob_seeds, ctx.params.ga.population);
  o.z_min = ctx.params.z_min;
  o.z_max = ctx.params.z_max;
  o.images[0] = frame.colourImage(0);
  o.images[1] = frame.colourImage(1);
  if (ctx.params.ga.max_frame_ms > 0.0 && ctx.frame_ms)
  {
    // The circles may take kOutlineBudgetShare of the frame's budget; the GA's first attempt gets the rest.
    o.out_of_time = [&ctx] { return ctx.frame_ms() > kOutlineBudgetShare * ctx.params.ga.max_frame_ms; };
  }
  const LabelImage labels[2] = {frame.labels.left, frame.labels.right};
  BlobSeeder seeder(ctx.setup, labels, o);
  BlobStart out = judgeBlobPoses(ctx, frame, labels, seeder.blobPoses(), refine_ms);
  // Blob poses of which none is valid (the best refused by its fit or its fitness) may be blobs of background that
  // happen to sit at the model's distances. Where they assign every sphere, the outlines are searched as if the
  // blobs had found nothing; where they lack one, first where their pose puts it (a ball hidden, not merged, leaves
  // three right ones), and if that holds no valid pose either, everywhere, the GA then getting both stages' poses.
  const auto none_holds = [&](const BlobStart& b)
  {
    return b.found && ((ctx.params.refine.enabled && !b.best.refined) ||
                       std::max(b.best.fitness, b.best.evidence_fitness) < ctx.params.validityFloor());
  };
  const bool trust_blobs = !none_holds(out) || seeder.canSearchOutlines(true);
  if (!seeder.canSearchOutlines(trust_blobs) || judgeSeed(ctx, out) == SeedVerdict::Explains)
  {
    return out;
  }
  const Pose* hint = out.found && out.best.refined ? &out.best.pose : nullptr;
  BlobStart more = judgeBlobPoses(ctx, frame, labels, seeder.withOutlines(trust_blobs, hint), refine_ms);
  if (trust_blobs && none_holds(out) && (none_holds(more) || !more.found))
  {
    BlobStart whole = judgeBlobPoses(ctx, frame, labels, seeder.withOutlines(false), refine_ms);
    if (whole.found && (!more.found || better(ctx.params, whole.best.refined, whole.best.fitness, more.best.refined,
                                              more.best.fitness)))
    {
      std::swap(whole, more);
    }
    more.poses.insert(more.poses.end(), whole.poses.begin(), whole.poses.end());
  }
  more.cut = seeder.cut();
  return more.found || !out.found ? more : out;
}

// The frame's budget as GaRequest::out_of_time (checked before each generation): null when the frame has none
// (ga.max_frame_ms 0, or no clock). It holds inside an attempt too, so any population or generation count ends at
// the budget plus one generation, with the best found so far.
std::function<bool()> outOfTime(const SearchContext& ctx)
{
  if (!(ctx.params.ga.max_frame_ms > 0.0) || !ctx.frame_ms)
  {
    return nullptr;
  }
  return [&ctx] { return ctx.frame_ms() > ctx.params.ga.max_frame_ms; };
}

}  // namespace

SearchResult coldSearch(SearchContext& ctx, const StereoFrame& frame,
                        const std::function<std::vector<StereoLabels>(const PyramidBudget&)>& make_pyramid,
                        const SearchSpace& space)
{
  const GaParams& ga = ctx.params.ga;
  SearchResult out;
  out.stop = StopReason::Restarts;
  BlobStart blobs = ctx.params.blob_seeds > 0 ? blobStart(ctx, frame, &out.refine_ms) : BlobStart();
  out.seeds = static_cast<int>(blobs.poses.size());
  const SeedVerdict verdict = judgeSeed(ctx, blobs);
  if (verdict == SeedVerdict::Explains)
  {
    ctx.ga.carry({blobs.best.pose}, {blobs.best.fitness});  // what a tracked next frame starts from
    out.best = std::move(blobs.best);
    out.from_blobs = true;
    out.stop = StopReason::Seed;
    out.settled = true;
    return out;
  }
  const Pose standing = blobs.best.pose;  // SeedVerdict::Stands: what the first attempt may confirm
  const std::function<bool()> out_of_time = outOfTime(ctx);
  const bool budgeted = static_cast<bool>(out_of_time);
  // The GA needs its levels and one generation: where the blob stage left no time for them, the frame ends at the
  // best blob pose (as an attempt that runs no generation would, its population the blob poses, unimproved).
  const std::vector<StereoLabels> pyramid = make_pyramid(PyramidBudget{ctx.frame_ms, ga.max_frame_ms});
  if (pyramid.empty() || (budgeted && out_of_time()))
  {
    if (blobs.found)
    {
      ctx.ga.carry({blobs.best.pose}, {blobs.best.fitness});
      out.best = std::move(blobs.best);
      out.from_blobs = true;
      out.settled = !blobs.cut;
    }
    out.stop = StopReason::Budget;
    out.cut = true;
    return out;
  }
  const int levels = static_cast<int>(pyramid.size());
  const PackedSpace packed = packSpace(space);
  double longest_ms = 0.0;  // the longest attempt so far: what the next one is expected to cost
  for (int attempt = 0; attempt <= ga.max_restarts; ++attempt)
  {
    const double start_ms = budgeted ? ctx.frame_ms() : 0.0;
    if (attempt > 0 && budgeted && start_ms + longest_ms > ga.max_frame_ms)
    {
      out.stop = StopReason::Budget;
      break;
    }
    // One request per attempt: every level, the population carried from level to level (on the device, when
    // the backend runs the GA there).
    GaRequest request;
    for (int level = 0; level < levels; ++level)
    {
      GaLevelRequest l;
      l.left = &pyramid[level].left;
      l.right = &pyramid[level].right;
      l.labels_id = pyramid[level].id;
      l.space = packed;
      l.generations =
          level + 1 < levels ? ga.generations / levels : ga.generations - (levels - 1) * (ga.generations / levels);
      l.stop_fitness = ga.stop_fitness;
      request.levels.push_back(l);
    }
    request.out_of_time = outOfTime(ctx);
    if (attempt == 0)
    {
      // The first attempt starts from the blobs' poses (the rest of its population random); restarts start fresh,
      // so that a distractor's blobs cannot hold every attempt.
      for (const Pose& p : blobs.poses)
      {
        request.seeds.push_back(ctx.ga.encode(packed, p));
      }
    }
    const GaOutcome o = runGeneticRequest(ctx, request);
    for (const GaLevelOutcome& lo : o.levels)
    {
      out.generations += lo.generations;
    }
    Candidate c = finish(ctx, resultOf(ctx.ga, o), frame, &out.refine_ms);
    // An attempt the budget cut is a search half done: its best so far, below min_fitness, may be a three-ball match
    // on background of a ball's colour that the rest of the attempt would have left (a photo_same_hue frame, cut
    // two generations before the attempt's end, had one 18 mm and 31 degrees off, at 0.002 above the blob pose). It
    // displaces no pose the search already holds.
    const bool unsettled = o.cut && c.fitness < ctx.params.min_fitness;
    const bool from_blobs =
        attempt == 0 && blobs.found &&
        (unsettled || better(ctx.params, blobs.best.refined, blobs.best.fitness, c.refined, c.fitness));
    if (from_blobs)
    {
      std::swap(c.population, blobs.best.population);  // the search's spread is the GA's
      std::swap(c.population_fitness, blobs.best.population_fitness);
      std::swap(c, blobs.best);
    }
    ++out.attempts;
    if (budgeted)
    {
      longest_ms = std::max(longest_ms, ctx.frame_ms() - start_ms);
    }
    // The first attempt confirms a standing blob pose when its best (the GA's, or the blob pose it did not beat)
    // is that pose: a whole GA run, most of it from random individuals, found nothing better elsewhere.
    const bool confirms = attempt == 0 && verdict == SeedVerdict::Stands && ga.agreement_m > 0.0 &&
                          sphereDistance(ctx.setup, c.pose, standing) <= ga.agreement_m;
    const bool agrees = confirms || (attempt > 0 && ga.agreement_m > 0.0 &&
                                     std::max(c.fitness, out.best.fitness) >= ctx.params.validityFloor() &&
                                     sphereDistance(ctx.setup, c.pose, out.best.pose) <= ga.agreement_m);
    if (attempt == 0 || (!unsettled && better(ctx.params, c.refined, c.fitness, out.best.refined, out.best.fitness)))
    {
      out.best = c;
      out.from_blobs = from_blobs;
      out.settled = !o.cut || (from_blobs && !blobs.cut);  // a cut attempt leaves a whole blob stage's pose settled
    }
    // With refinement on, a pose it cannot fit is not valid, whatever its fitness: it ends nothing.
    if (out.best.fitness >= ga.stop_fitness && (!ctx.params.refine.enabled || out.best.refined))
    {
      out.stop = StopReason::StopFitness;
      break;
    }
    if (o.cut)
    {
      out.stop = StopReason::Budget;
      break;
    }
    if (agrees)
    {
      out.stop = StopReason::Agreement;
      break;
    }
    // Restarts cannot make a frame valid when the colours in view cannot reach min_fitness at any pose: a frame
    // without the marker then costs one attempt. Checked only once a restart is due, so frames found at the
    // first attempt never pay for it.
    if (attempt == 0 && fitnessBound(ctx.setup, frame.labels) < ctx.params.validityFloor())
    {
      out.stop = StopReason::FitnessBound;
      break;
    }
    // Nowhere in either image do three of the model's colours form blobs that pair across the images and sit at
    // the model's distances: the marker is not in view as a whole (`accuracy --conditions -v`: of 330 frames of
    // every room condition one had no blob pose, and its first attempt found it). Restarts would spend the budget on a
    // frame without it.
    if (attempt == 0 && ctx.params.blob_seeds > 0 && blobs.poses.empty())
    {
      out.stop = StopReason::NoBlobs;
      break;
    }
  }
  out.cut = blobs.cut || out.stop == StopReason::Budget;
  return out;
}

SearchResult trackingSearch(SearchContext& ctx, const StereoFrame& frame, const Pose& last)
{
  const StereoLabels& labels = frame.labels;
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
  GaRequest request;
  GaLevelRequest l;
  l.left = &labels.left;
  l.right = &labels.right;
  l.labels_id = labels.id;
  l.space = packSpace(s);
  l.generations = ctx.params.tracking.generations;
  request.levels.push_back(l);
  request.out_of_time = outOfTime(ctx);
  // Seeded with the last pose and the carried population, encoded into this frame's box on the host.
  const std::size_t size = static_cast<std::size_t>(ctx.params.ga.population);
  request.seeds.push_back(ctx.ga.encode(l.space, last));
  for (std::size_t i = 0; i < ctx.ga.population().size() && request.seeds.size() < size; ++i)
  {
    request.seeds.push_back(ctx.ga.encode(l.space, ctx.ga.population()[i]));
  }
  const GaOutcome o = runGeneticRequest(ctx, request);
  SearchResult out;
  out.generations = o.levels.back().generations;
  out.attempts = 1;
  // A tracked frame has no stop fitness: it refines the track to the end (or to the budget).
  out.stop = o.cut ? StopReason::Budget : StopReason::Generations;
  out.best = finish(ctx, resultOf(ctx.ga, o), frame, &out.refine_ms);
  out.settled = true;  // near the last frame's pose, which was
  return out;
}

}  // namespace stereo_ga_pose
