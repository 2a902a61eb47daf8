#include "stereo_ga_pose/core/pose_estimator.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "stereo_ga_pose/core/errors.h"
#include "yaml_util.h"

namespace stereo_ga_pose
{
namespace
{
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Reads the keys of one section, rejecting unknown ones so a typo cannot silently keep a default.
class Section
{
 public:
  Section(const YAML::Node& root, const std::string& name, const std::string& src, std::set<std::string> known)
      : src_(src), name_(name)
  {
    if (!root[name])
    {
      return;
    }
    node_.reset(root[name]);
    if (!node_.IsMap())
    {
      throw ConfigError(src + ": field '" + name + "' must be a map");
    }
    for (const auto& kv : node_)
    {
      const std::string key = kv.first.as<std::string>();
      if (!known.count(key))
      {
        std::string list;
        for (const auto& k : known)
        {
          list += (list.empty() ? "" : ", ") + k;
        }
        throw ConfigError(src + ": unknown field '" + name + "." + key + "' (known: " + list + ")");
      }
    }
  }
  std::string field(const std::string& key) const { return name_ + "." + key; }
  void get(const std::string& key, int* v) const
  {
    if (node_ && node_[key])
    {
      *v = yaml_util::as<int>(node_[key], src_, field(key), "an integer");
    }
  }
  void get(const std::string& key, double* v) const
  {
    if (node_ && node_[key])
    {
      *v = yaml_util::asFinite(node_[key], src_, field(key));
    }
  }
  void get(const std::string& key, bool* v) const
  {
    if (node_ && node_[key])
    {
      *v = yaml_util::as<bool>(node_[key], src_, field(key), "true or false");
    }
  }
  void get(const std::string& key, std::uint64_t* v) const
  {
    if (node_ && node_[key])
    {
      *v = yaml_util::as<std::uint64_t>(node_[key], src_, field(key), "a non-negative integer");
    }
  }
  void get(const std::string& key, std::string* v) const
  {
    if (node_ && node_[key])
    {
      *v = yaml_util::as<std::string>(node_[key], src_, field(key), "a string");
    }
  }
  void list(const std::string& key, std::vector<int>* out) const
  {
    if (node_ && node_[key])
    {
      if (!node_[key].IsSequence() || node_[key].size() == 0)
      {
        throw ConfigError(src_ + ": field '" + field(key) + "' must be a non-empty list of integers");
      }
      out->clear();
      for (std::size_t i = 0; i < node_[key].size(); ++i)
      {
        out->push_back(
            yaml_util::as<int>(node_[key][i], src_, field(key) + "[" + std::to_string(i) + "]", "an integer (pixels)"));
      }
    }
  }
  void range(const std::string& key, double* lo, double* hi) const
  {
    if (node_ && node_[key])
    {
      const auto r = yaml_util::numbers(node_[key], src_, field(key), 2);
      if (!(r[0] < r[1]))
      {
        throw ConfigError(src_ + ": field '" + field(key) + "' must be [min, max] with min < max");
      }
      *lo = r[0];
      *hi = r[1];
    }
  }

 private:
  YAML::Node node_;
  std::string src_, name_;
};
}  // namespace

EstimatorParams EstimatorParams::paperPreset()
{
  EstimatorParams p;
  p.ga = GaParams::paperPreset();
  p.refine.enabled = false;
  p.dilation_px = {0};
  return p;
}

EstimatorParams EstimatorParams::fromYamlString(const std::string& text, const std::string& src)
{
  const YAML::Node root = yaml_util::parse(text, src);
  if (root.IsNull())
  {
    return EstimatorParams();
  }
  if (!root.IsMap())
  {
    throw ConfigError(src + ": the parameter file must be a YAML map");
  }
  EstimatorParams p;
  if (root["preset"])
  {
    const std::string preset = yaml_util::as<std::string>(root["preset"], src, "preset", "'default' or 'paper'");
    if (preset == "paper")
    {
      p = paperPreset();
    }
    else if (preset != "default")
    {
      throw ConfigError(src + ": field 'preset' must be 'default' or 'paper', got '" + preset + "'");
    }
  }
  if (root["backend"])
  {
    p.backend = yaml_util::as<std::string>(root["backend"], src, "backend", "a backend name");
  }
  if (root["threads"])
  {
    p.threads = yaml_util::as<int>(root["threads"], src, "threads", "an integer (0 = all cores)");
  }
  if (root["min_fitness"])
  {
    p.min_fitness = yaml_util::asFinite(root["min_fitness"], src, "min_fitness");
  }
  const Section ocl(root, "opencl", src, {"platform", "device_type", "kernel_dir"});
  ocl.get("platform", &p.opencl.platform);
  ocl.get("device_type", &p.opencl.device_type);
  ocl.get("kernel_dir", &p.opencl.kernel_dir);
  const Section xrt(root, "xrt", src, {"device", "xclbin", "kernel", "timeout_ms"});
  xrt.get("device", &p.xrt.device);
  xrt.get("xclbin", &p.xrt.xclbin);
  xrt.get("kernel", &p.xrt.kernel);
  xrt.get("timeout_ms", &p.xrt.timeout_ms);
  const Section ga(root, "ga", src,
                   {"population", "generations", "elite", "bits_per_gene", "crossover_rate", "mutation_rate",
                    "random_fraction", "anchor_rate", "anchor_max_angle_deg", "stop_fitness", "max_restarts", "seed"});
  ga.get("population", &p.ga.population);
  ga.get("generations", &p.ga.generations);
  ga.get("elite", &p.ga.elite);
  ga.get("bits_per_gene", &p.ga.bits_per_gene);
  ga.get("crossover_rate", &p.ga.crossover_rate);
  ga.get("mutation_rate", &p.ga.mutation_rate);
  ga.get("random_fraction", &p.ga.random_fraction);
  ga.get("anchor_rate", &p.ga.anchor_rate);
  ga.get("anchor_max_angle_deg", &p.ga.anchor_max_angle_deg);
  ga.get("stop_fitness", &p.ga.stop_fitness);
  ga.get("max_restarts", &p.ga.max_restarts);
  ga.get("seed", &p.ga.seed);

  const Section search(root, "search", src, {"mode", "z_range", "x_range", "y_range", "max_n", "dilation_px"});
  std::string mode = p.search_mode == SearchSpace::Mode::Box ? "box" : "frustum";
  search.get("mode", &mode);
  if (mode == "box")
  {
    p.search_mode = SearchSpace::Mode::Box;
  }
  else if (mode == "frustum")
  {
    p.search_mode = SearchSpace::Mode::Frustum;
  }
  else
  {
    throw ConfigError(src + ": field 'search.mode' must be 'frustum' or 'box', got '" + mode + "'");
  }
  search.range("z_range", &p.z_min, &p.z_max);
  search.range("x_range", &p.x_min, &p.x_max);
  search.range("y_range", &p.y_min, &p.y_max);
  search.get("max_n", &p.n_max);
  search.list("dilation_px", &p.dilation_px);

  const Section tr(root, "tracking", src, {"enabled", "generations", "position_window_m", "rotation_window"});
  tr.get("enabled", &p.tracking.enabled);
  tr.get("generations", &p.tracking.generations);
  tr.get("position_window_m", &p.tracking.position_window_m);
  tr.get("rotation_window", &p.tracking.rotation_window);

  const Section rf(root, "refine", src,
                   {"enabled", "iterations", "window_scale", "min_area_ratio", "max_area_ratio", "max_residual_m",
                    "fitness_tolerance"});
  rf.get("enabled", &p.refine.enabled);
  rf.get("iterations", &p.refine.iterations);
  rf.get("window_scale", &p.refine.window_scale);
  rf.get("min_area_ratio", &p.refine.min_area_ratio);
  rf.get("max_area_ratio", &p.refine.max_area_ratio);
  rf.get("fitness_tolerance", &p.refine.fitness_tolerance);
  rf.get("max_residual_m", &p.refine.max_residual_m);
  p.validate(src);
  return p;
}

EstimatorParams EstimatorParams::loadFile(const std::string& path)
{
  return fromYamlString(yaml_util::readFile(path, "parameter file"), path);
}

void EstimatorParams::validate(const std::string& src) const
{
  ga.validate(src);
  const auto fail = [&](const std::string& m) { throw ConfigError(src + ": " + m); };
  if (threads < 0 || threads > 256)
  {
    fail("threads must be in [0, 256] (0 = all cores)");
  }
  if (!(min_fitness >= -0.5 && min_fitness <= 0.5))
  {
    fail("min_fitness must be in [-0.5, 0.5] (the fitness range)");
  }
  if (!(z_min > 0.0 && z_min < z_max))
  {
    fail("search.z_range must satisfy 0 < min < max");
  }
  if (!(n_max > 0.0 && n_max <= 1.0))
  {
    fail("search.max_n must be in (0, 1]");
  }
  if (dilation_px.empty() || dilation_px.back() != 0 ||
      std::any_of(dilation_px.begin(), dilation_px.end(), [](int d) { return d < 0 || d > 100; }))
  {
    fail("search.dilation_px must list pixel radii in [0, 100] ending with 0, e.g. [12, 4, 0]");
  }
  if (ga.generations < static_cast<int>(dilation_px.size()) - 1)
  {
    fail("ga.generations must be at least one per coarse level of search.dilation_px");
  }
  if (tracking.generations < 1)
  {
    fail("tracking.generations must be >= 1");
  }
  if (!(tracking.position_window_m > 0.0) || !(tracking.rotation_window > 0.0))
  {
    fail("tracking.position_window_m and tracking.rotation_window must be positive");
  }
  if (refine.iterations < 1 || !(refine.window_scale > 1.0) || !(refine.min_area_ratio < refine.max_area_ratio))
  {
    fail("refine: iterations >= 1, window_scale > 1 and min_area_ratio < max_area_ratio are required");
  }
}

PoseEstimator::PoseEstimator(const ObjectModel& model, const StereoRig& rig, const EstimatorParams& params,
                             std::unique_ptr<FitnessBackend> backend)
    : model_(model), classifier_(model.colors), rig_(rig), params_(params), backend_(std::move(backend))
{
  params_.validate("estimator parameters");
  if (model_.spheres.empty())
  {
    throw ConfigError("object model has no spheres");
  }
  if (!backend_)
  {
    BackendOptions bo;
    bo.name = params_.backend;
    bo.threads = params_.threads;
    bo.opencl = params_.opencl;
    bo.xrt = params_.xrt;
    BackendChoice choice = selectBackend(bo);
    backend_ = std::move(choice.backend);
    backend_reason_ = choice.reason;
  }
  else
  {
    backend_reason_ = "backend " + backend_->name() + " (given by the caller)";
  }
  setup_ = EvaluationSetup::build(model_, rig_);
  backend_->configure(setup_);
  search_ = std::make_unique<GeneticSearch>(params_.ga, *backend_);
  std::vector<Eigen::Vector3d> anchors;
  for (const auto& s : model_.spheres)
  {
    anchors.push_back(s.center);
  }
  search_->setAnchors(anchors);
}

std::string PoseEstimator::backendReason() const
{
  const std::string failure = backendFailure(*backend_);
  return failure.empty() ? backend_reason_ : "backend cpu: the device failed while running, fell back: " + failure;
}

void PoseEstimator::reset()
{
  have_track_ = false;
  search_->reset();
}

void PoseEstimator::setRig(const StereoRig& rig)
{
  rig_ = rig;
  setup_ = EvaluationSetup::build(model_, rig_);
  backend_->configure(setup_);
  have_track_ = false;
}

SearchSpace PoseEstimator::coldSpace() const
{
  SearchSpace s;
  s.mode = params_.search_mode;
  const CameraCalibration& c = rig_.camera(0);
  if (s.mode == SearchSpace::Mode::Frustum)
  {
    // Normalized image coordinates of the left image's border: every position decodes into view.
    s.lo[0] = (-0.5 - c.cx()) / c.fx();
    s.hi[0] = (c.width - 0.5 - c.cx()) / c.fx();
    s.lo[1] = (-0.5 - c.cy()) / c.fy();
    s.hi[1] = (c.height - 0.5 - c.cy()) / c.fy();
  }
  else
  {
    s.lo[0] = params_.x_min;
    s.hi[0] = params_.x_max;
    s.lo[1] = params_.y_min;
    s.hi[1] = params_.y_max;
  }
  s.lo[2] = params_.z_min;
  s.hi[2] = params_.z_max;
  for (int i = 3; i < 6; ++i)
  {
    s.lo[i] = -params_.n_max;
    s.hi[i] = params_.n_max;
  }
  return s;
}

void PoseEstimator::checkImage(const cv::Mat& img, int cam) const
{
  const char* name = cam == 0 ? "left image" : "right image";
  const CameraCalibration& c = rig_.camera(cam);
  if (img.empty())
  {
    throw InputError(std::string(name) + " is empty");
  }
  if (img.cols != c.width || img.rows != c.height)
  {
    throw InputError(std::string(name) + " is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                     " but its calibration says " + std::to_string(c.width) + "x" + std::to_string(c.height));
  }
}

PoseEstimate PoseEstimator::estimate(const cv::Mat& left, const cv::Mat& right, PixelOrder order)
{
  const auto t0 = Clock::now();
  checkImage(left, 0);
  checkImage(right, 1);
  // A tracked frame can only look near the last pose: classify just that region of each image.
  const bool roi = params_.tracking.enabled && have_track_;
  const cv::Rect lr = roi ? trackingRegion(0) : cv::Rect(0, 0, left.cols, left.rows);
  const cv::Rect rr = roi ? trackingRegion(1) : cv::Rect(0, 0, right.cols, right.rows);
  const LabelImage l = classifier_.classify(left, order, lr, "left image");
  const LabelImage r = classifier_.classify(right, order, rr, "right image");
  const double classify_ms = msSince(t0);
  PoseEstimate e = estimateFromLabels(l, r);
  e.timing.classify_ms = classify_ms;
  e.classified_fraction = static_cast<double>(lr.area() + rr.area()) /  // both already clipped to the image
                          (static_cast<double>(left.total()) + static_cast<double>(right.total()));
  e.timing.total_ms = msSince(t0);
  return e;
}

cv::Rect PoseEstimator::trackingRegion(int cam) const
{
  const CameraCalibration& c = rig_.camera(cam);
  const cv::Rect full(0, 0, c.width, c.height);
  // Every evaluation point of a tracked pose lies within `reach` of the last position: the origin moves at
  // most w * sqrt(3) (the box corner), and a point sits at most |centre| + outer radius * R_px from the
  // origin, where the outer radius in metres is at most outer_radius * R * d / sqrt(d^2 - R^2) <= 2 R *
  // outer_radius whenever d >= 1.16 R (nearer, the sphere fills the view and no bound helps).
  double max_outer = params_.refine.window_scale;
  for (double r : model_.sampling.outer_radii)
  {
    max_outer = std::max(max_outer, r);
  }
  double reach = 0.0;
  for (const auto& s : model_.spheres)
  {
    reach = std::max(reach, s.center.norm() + 2.0 * max_outer * s.radius);
  }
  reach += params_.tracking.position_window_m * std::sqrt(3.0);
  // The image of that ball, axis by axis: u depends on x/z only, so the ball's u-range is bounded by the
  // tangents from the optical centre to its disc in the x-z plane (likewise v with y-z).
  const Eigen::Vector3d C = last_pose_.t - rig_.centre(cam);
  const auto range = [&](double a, double z, double f, double c, double* lo, double* hi)
  {
    const double d = std::hypot(a, z);
    if (!(d > reach * 1.01) || !(z > 0.0))
    {
      return false;
    }
    const double mid = std::atan2(a, z), half = std::asin(reach / d);
    if (mid - half <= -M_PI / 2 + 1e-3 || mid + half >= M_PI / 2 - 1e-3)
    {
      return false;
    }
    *lo = c + f * std::tan(mid - half);
    *hi = c + f * std::tan(mid + half);
    return true;
  };
  double u0, u1, v0, v1;
  if (!range(C.x(), C.z(), c.fx(), c.cx(), &u0, &u1) || !range(C.y(), C.z(), c.fy(), c.cy(), &v0, &v1))
  {
    return full;  // the region reaches beside or behind the camera: no useful bound
  }
  const cv::Rect box(static_cast<int>(std::floor(u0)) - 2, static_cast<int>(std::floor(v0)) - 2,
                     static_cast<int>(std::ceil(u1 - u0)) + 5, static_cast<int>(std::ceil(v1 - v0)) + 5);
  return box & full;
}

Eigen::Matrix<double, 6, 6> PoseEstimator::refinedCovariance(const Pose& est) const
{
  // The refined pose is a least-squares rigid fit to triangulated sphere centres. Each centre is a blob
  // centroid seen with about kCentroidPx of error per image axis, i.e. sigma_x = sigma_y = s z / f and
  // sigma_z = s z^2 / (f b) in metres; linearizing p' = p + dt + dtheta x (R c) gives J = [I, -[R c]x] and
  // the pose covariance (sum J^T W J)^-1 over the spheres.
  constexpr double kCentroidPx = 0.15;
  const double f = rig_.camera(0).fx(), b = std::abs(rig_.baseline());
  const Eigen::Matrix3d R = est.q.normalized().toRotationMatrix();
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& s : model_.spheres)
  {
    const Eigen::Vector3d q = R * s.center;
    const double z = std::max((q + est.t).z(), 1e-3);
    const double sxy = kCentroidPx * z / f, sz = kCentroidPx * z * z / (f * b);
    const Eigen::Vector3d w(1.0 / (sxy * sxy), 1.0 / (sxy * sxy), 1.0 / (sz * sz));
    Eigen::Matrix<double, 3, 6> J;
    J.leftCols<3>().setIdentity();
    J.rightCols<3>() << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;
    H += J.transpose() * w.asDiagonal() * J;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(H);
  return lu.isInvertible() ? Eigen::Matrix<double, 6, 6>(lu.inverse()) : covariance(est);
}

Eigen::Matrix<double, 6, 6> PoseEstimator::covariance(const Pose& est) const
{
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  const auto& pop = search_->population();
  const auto& fit = search_->populationFitness();
  const std::size_t k = std::min(pop.size(), std::max<std::size_t>(5, pop.size() / 10));
  std::size_t used = 0;
  for (std::size_t i = 0; i < k; ++i)
  {
    if (fit[i] < fit[0] - 0.1)
    {
      break;  // only individuals near the optimum say how well it is determined
    }
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = pop[i].t - est.t;
    const Eigen::AngleAxisd aa((pop[i].q * est.q.conjugate()).normalized());
    d.tail<3>() = aa.angle() * aa.axis();
    C += d * d.transpose();
    ++used;
  }
  if (used > 0)
  {
    C /= static_cast<double>(used);
  }
  // Floor: a quarter pixel of image error, turned into metres and radians at this depth.
  double extent = 0.0;
  for (const auto& s : model_.spheres)
  {
    extent = std::max(extent, s.center.norm());
  }
  const double f = rig_.camera(0).fx(), z = std::max(est.t.z(), 1e-3), px = 0.25;
  const double s_xy = px * z / f, s_z = px * z * z / (f * std::abs(rig_.baseline()));
  const double s_rot = px * z / (f * std::max(extent, 1e-3));
  const double floor[6] = {s_xy, s_xy, s_z, s_rot, s_rot, s_rot};
  for (int i = 0; i < 6; ++i)
  {
    C(i, i) += floor[i] * floor[i];
  }
  return C;
}

PoseEstimate PoseEstimator::finishCandidate(const GeneticSearch::Result& r, const LabelImage& left,
                                            const LabelImage& right, double* refine_ms)
{
  PoseEstimate e;
  e.pose = r.best;
  e.fitness = r.fitness;
  e.counts = r.counts;
  if (!params_.refine.enabled)
  {
    return e;
  }
  const auto t1 = Clock::now();
  const LabelImage labels[2] = {left, right};
  const RefineResult rr = refineByCentroids(setup_, labels, r.best, params_.refine);
  if (rr.ok)
  {
    std::vector<StereoCounts> c;
    backend_->evaluate({rr.pose}, c);  // the exact labels are on the backend when this runs
    const double f = fitnessFromCounts(c[0]);
    if (f >= r.fitness - params_.refine.fitness_tolerance)
    {
      e.pose = rr.pose;
      e.fitness = f;
      e.counts = c[0];
      e.refined = true;
    }
  }
  *refine_ms += msSince(t1);
  return e;
}

double PoseEstimator::fitnessBound(const LabelImage& left, const LabelImage& right) const
{
  const EvaluationSetup& setup = setup_;
  const int points = setup.pointsPerCamera();
  if (points <= 0)
  {
    return 0.0;
  }
  double bound = 0.0;
  for (const LabelImage* l : {&left, &right})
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

PoseEstimate PoseEstimator::estimateFromLabels(const LabelImage& left, const LabelImage& right)
{
  const auto t0 = Clock::now();
  PoseEstimate e;
  double refine_ms = 0.0;
  int generations = 0;
  bool tracked = false;
  if (params_.tracking.enabled && have_track_)
  {
    SearchSpace s;
    s.mode = SearchSpace::Mode::Box;
    const Eigen::Vector3d n = Pose::vectorPart(last_pose_.q);
    const double w = params_.tracking.position_window_m;
    const double rw = params_.tracking.rotation_window;
    for (int i = 0; i < 3; ++i)
    {
      s.lo[i] = last_pose_.t[i] - w;
      s.hi[i] = last_pose_.t[i] + w;
      s.lo[i + 3] = std::max(-1.0, n[i] - rw);
      s.hi[i + 3] = std::min(1.0, n[i] + rw);
    }
    backend_->upload(left, right);
    std::vector<Pose> seeds;
    seeds.push_back(last_pose_);
    seeds.insert(seeds.end(), search_->population().begin(), search_->population().end());
    const GeneticSearch::Result r = search_->run(s, params_.tracking.generations, &seeds);
    generations = r.generations;
    e = finishCandidate(r, left, right, &refine_ms);
    tracked = true;
  }
  else
  {
    // Coarse to fine: the same population climbs dilated labels first, then the exact ones. A run that
    // ends (after refinement) below stop_fitness is restarted from a fresh population; the best run wins.
    const SearchSpace space = coldSpace();
    const int levels = static_cast<int>(params_.dilation_px.size());
    const int nc = static_cast<int>(model_.colors.size());
    std::vector<std::pair<LabelImage, LabelImage>> pyramid;
    for (int level = 0; level + 1 < levels; ++level)
    {
      const int d = params_.dilation_px[level];
      pyramid.emplace_back(dilateLabels(left, d, nc), dilateLabels(right, d, nc));
    }
    pyramid.emplace_back(left, right);
    for (int attempt = 0; attempt <= params_.ga.max_restarts; ++attempt)
    {
      GeneticSearch::Result r;
      for (int level = 0; level < levels; ++level)
      {
        const int g = level + 1 < levels ? params_.ga.generations / levels
                                         : params_.ga.generations - (levels - 1) * (params_.ga.generations / levels);
        backend_->upload(pyramid[level].first, pyramid[level].second);
        const std::vector<Pose> carried = level > 0 ? search_->population() : std::vector<Pose>();
        r = search_->run(space, g, level > 0 ? &carried : nullptr, params_.ga.stop_fitness);
        generations += r.generations;
      }
      const PoseEstimate candidate = finishCandidate(r, left, right, &refine_ms);
      if (attempt == 0 || candidate.fitness > e.fitness)
      {
        e = candidate;
      }
      if (e.fitness >= params_.ga.stop_fitness)
      {
        break;
      }
      // Restarts cannot make a frame valid when the colours in view cannot reach min_fitness at any pose: an
      // inner point only scores on its sphere's colour, so sum(inner points of spheres whose colour is in
      // the image) / points bounds each camera's fitness. A frame without the marker then costs one attempt.
      // Checked only here, once a restart is due, so frames found at the first attempt never pay for it.
      if (attempt == 0 && fitnessBound(left, right) < params_.min_fitness)
      {
        break;
      }
    }
  }
  e.backend = backend_->name();
  e.tracked = tracked;
  e.generations = generations;
  e.timing.refine_ms = refine_ms;
  e.timing.search_ms = msSince(t0) - refine_ms;
  e.covariance = e.refined ? refinedCovariance(e.pose) : covariance(e.pose);
  e.valid = std::isfinite(e.fitness) && e.pose.t.allFinite() && e.pose.q.coeffs().allFinite() &&
            e.fitness >= params_.min_fitness;
  have_track_ = params_.tracking.enabled && e.valid;
  if (have_track_)
  {
    last_pose_ = e.pose;
  }
  e.timing.total_ms = msSince(t0);
  return e;
}

}  // namespace stereo_ga_pose
