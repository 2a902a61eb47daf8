#include "stereo_ga_pose/core/param_schema.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "stereo_ga_pose/core/errors.h"
#include "yaml_util.h"

namespace stereo_ga_pose
{
namespace
{
using P = EstimatorParams;

std::string num(double v)
{
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  std::string s = buf;
  if (s.find_first_of(".eE") == std::string::npos && s.find("inf") == std::string::npos)
  {
    s += ".0";
  }
  return s;
}

// Builders: `ref` maps a parameter set to the field, the one place a path meets its member.

// The fields every spec has; the builders below add how to read and show a value.
ParamSpec spec(const std::string& path, const std::string& type, const std::string& desc, const std::string& reconf)
{
  ParamSpec s;
  s.path = path;
  s.type = type;
  s.description = desc;
  s.reconfigure = reconf;
  return s;
}

ParamSpec bounded(ParamSpec s, double lo, double hi)
{
  s.min = lo;
  s.max = hi;
  s.bounded = true;
  return s;
}

template <typename Ref>
ParamSpec boolean(const std::string& path, Ref ref, const std::string& desc, const std::string& reconf = "")
{
  ParamSpec s = spec(path, "bool", desc, reconf);
  s.read = [ref, path](P& p, const YAML::Node& n, const std::string& src)
  { ref(p) = yaml_util::as<bool>(n, src, path, "true or false"); };
  s.show = [ref](const P& p) { return std::string(ref(const_cast<P&>(p)) ? "true" : "false"); };
  return s;
}

template <typename T, typename Ref>
ParamSpec integer(const std::string& path, Ref ref, double lo, double hi, const std::string& desc,
                  const std::string& reconf = "")
{
  ParamSpec s = bounded(spec(path, "int", desc, reconf), lo, hi);
  s.read = [ref, path](P& p, const YAML::Node& n, const std::string& src)
  { ref(p) = yaml_util::as<T>(n, src, path, "an integer"); };
  s.show = [ref](const P& p) { return std::to_string(ref(const_cast<P&>(p))); };
  s.numbers = [ref](const P& p) { return std::vector<double>{static_cast<double>(ref(const_cast<P&>(p)))}; };
  return s;
}

template <typename Ref>
ParamSpec real(const std::string& path, Ref ref, double lo, double hi, const std::string& desc,
               const std::string& reconf = "")
{
  ParamSpec s = bounded(spec(path, "double", desc, reconf), lo, hi);
  s.read = [ref, path](P& p, const YAML::Node& n, const std::string& src)
  { ref(p) = yaml_util::asFinite(n, src, path); };
  s.show = [ref](const P& p) { return num(ref(const_cast<P&>(p))); };
  s.numbers = [ref](const P& p) { return std::vector<double>{ref(const_cast<P&>(p))}; };
  return s;
}

// A string setting: `get` gives the value, `set` stores one that passed the choices (none given: any string).
template <typename Get, typename Set>
ParamSpec choice(const std::string& path, Get get, Set set, std::vector<std::string> choices, const std::string& desc)
{
  ParamSpec s = spec(path, "string", desc, "");
  s.choices = choices;
  s.read = [set, path, choices](P& p, const YAML::Node& n, const std::string& src)
  {
    const std::string v = yaml_util::as<std::string>(n, src, path, "a string");
    if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end())
    {
      std::string list;
      for (const auto& c : choices)
      {
        list += (list.empty() ? "'" : ", '") + c + "'";
      }
      throw ConfigError(src + ": field '" + path + "' must be one of " + list + ", got '" + clipped(v) + "'");
    }
    set(p, v);
  };
  s.show = [get](const P& p)
  {
    const std::string v = get(p);
    return v.empty() ? std::string("\"\"") : v;
  };
  return s;
}

template <typename Ref>
ParamSpec text(const std::string& path, Ref ref, std::vector<std::string> choices, const std::string& desc)
{
  return choice(
      path, [ref](const P& p) { return ref(const_cast<P&>(p)); }, [ref](P& p, const std::string& v) { ref(p) = v; },
      choices, desc);
}

template <typename Lo, typename Hi>
ParamSpec range(const std::string& path, Lo lo_ref, Hi hi_ref, double lo, double hi, const std::string& desc)
{
  ParamSpec s;
  s.path = path;
  s.type = "range";
  s.min = lo;
  s.max = hi;
  s.bounded = true;
  s.description = desc;
  s.read = [lo_ref, hi_ref, path](P& p, const YAML::Node& n, const std::string& src)
  {
    const auto r = yaml_util::numbers(n, src, path, 2);
    if (!(r[0] < r[1]))
    {
      throw ConfigError(src + ": field '" + path + "' must be [min, max] with min < max");
    }
    lo_ref(p) = r[0];
    hi_ref(p) = r[1];
  };
  s.show = [lo_ref, hi_ref](const P& p)
  { return "[" + num(lo_ref(const_cast<P&>(p))) + ", " + num(hi_ref(const_cast<P&>(p))) + "]"; };
  s.numbers = [lo_ref, hi_ref](const P& p) {
    return std::vector<double>{lo_ref(const_cast<P&>(p)), hi_ref(const_cast<P&>(p))};
  };
  return s;
}

std::vector<ParamSpec> build()
{
  std::vector<ParamSpec> v;
  // First in the table, so the loader applies it before any other key overrides the preset's values.
  v.push_back(choice(
      "preset", [](const P&) { return std::string("default"); },
      [](P& p, const std::string& v)
      {
        if (v == "paper")
        {
          p = EstimatorParams::paperPreset();
        }
      },
      {"default", "paper"},
      "`paper` starts from the paper's settings (40 individuals, 50 generations, one level, "
      "no restarts, no refinement); the other keys still override it"));
  v.push_back(text(
      "backend", [](P& p) -> std::string& { return p.backend; }, {},
      "fitness backend: cpu, cpu_reference, hls_csim, hls_ga_csim, opencl, opencl_ga, xrt, xrt_ga or auto "
      "(`estimate --list-backends`; the _ga ones run the whole GA on the device); "
      "a device that cannot start or fails falls back to cpu"));
  v.push_back(integer<int>(
      "threads", [](P& p) -> int& { return p.threads; }, 0, 256,
      "CPU threads scoring a population (0 = all cores); results do not depend on it"));
  {
    ParamSpec s = real(
        "min_fitness", [](P& p) -> double& { return p.min_fitness; }, -0.5, 0.5,
        "estimates below this fitness (paper Eq. 3, 0.5 = perfect) are not valid; tracking then "
        "searches widely again",
        "min_fitness");
    s.rebuilds = false;
    v.push_back(s);
  }
  v.push_back(integer<int>(
      "opencl.platform", [](P& p) -> int& { return p.opencl.platform; }, -1, 64,
      "OpenCL platform index (-1: the first with a matching device)"));
  v.push_back(text(
      "opencl.device_type", [](P& p) -> std::string& { return p.opencl.device_type; },
      {"any", "gpu", "accelerator", "cpu"}, "OpenCL device type"));
  v.push_back(text(
      "opencl.kernel_dir", [](P& p) -> std::string& { return p.opencl.kernel_dir; }, {},
      "folder of sgp_fitness.cl; empty: the installed package's kernel/"));
  v.push_back(integer<int>(
      "xrt.device", [](P& p) -> int& { return p.xrt.device; }, 0, 64, "XRT device index"));
  v.push_back(text(
      "xrt.xclbin", [](P& p) -> std::string& { return p.xrt.xclbin; }, {},
      "xclbin built by kernel/Makefile (needs Vitis)"));
  v.push_back(text(
      "xrt.kernel", [](P& p) -> std::string& { return p.xrt.kernel; }, {}, "kernel name in the xclbin"));
  v.push_back(integer<int>(
      "xrt.timeout_ms", [](P& p) -> int& { return p.xrt.timeout_ms; }, 1, 600000,
      "a kernel run that takes longer is abandoned and the CPU takes over"));

  v.push_back(integer<int>(
      "ga.population", [](P& p) -> int& { return p.ga.population; }, 4, 20000, "GA individuals", "ga_population"));
  v.push_back(integer<int>(
      "ga.generations", [](P& p) -> int& { return p.ga.generations; }, 0, 10000,
      "generations per cold search attempt, split evenly over search.dilation_px levels", "ga_generations"));
  v.push_back(integer<int>(
      "ga.elite", [](P& p) -> int& { return p.ga.elite; }, 0, 20000,
      "best individuals copied unchanged into the next generation (< population)"));
  v.push_back(integer<int>(
      "ga.bits_per_gene", [](P& p) -> int& { return p.ga.bits_per_gene; }, 2, 30,
      "binary code length of each of x, y, z, n1, n2, n3"));
  v.push_back(real(
      "ga.crossover_rate", [](P& p) -> double& { return p.ga.crossover_rate; }, 0, 1,
      "chance a child takes genes from a second high-fitness parent", "ga_crossover_rate"));
  v.push_back(real(
      "ga.mutation_rate", [](P& p) -> double& { return p.ga.mutation_rate; }, 0, 1, "chance per bit of a child to flip",
      "ga_mutation_rate"));
  v.push_back(real(
      "ga.random_fraction", [](P& p) -> double& { return p.ga.random_fraction; }, 0, 0.99,
      "share of each generation replaced by random individuals"));
  v.push_back(real(
      "ga.anchor_rate", [](P& p) -> double& { return p.ga.anchor_rate; }, 0, 1,
      "chance a child is its parent turned about one of the model's spheres"));
  v.push_back(real(
      "ga.anchor_max_angle_deg", [](P& p) -> double& { return p.ga.anchor_max_angle_deg; }, 0.001, 180,
      "largest such turn, degrees"));
  v.push_back(real(
      "ga.stop_fitness", [](P& p) -> double& { return p.ga.stop_fitness; }, -0.5, 2.0,
      "a run stops once its best reaches this (above 0.5: never)"));
  v.push_back(integer<int>(
      "ga.max_restarts", [](P& p) -> int& { return p.ga.max_restarts; }, 0, 100,
      "cold runs ending below stop_fitness start again (best run wins)", "ga_max_restarts"));
  v.push_back(real(
      "ga.agreement_m", [](P& p) -> double& { return p.ga.agreement_m; }, 0, 1,
      "a cold search stops when a restart finds the best earlier attempt's pose again (every sphere centre "
      "within this, metres) at min_fitness or above; 0: never"));
  {
    ParamSpec s = real(
        "ga.max_frame_ms", [](P& p) -> double& { return p.ga.max_frame_ms; }, 0, 100000,
        "a frame's search budget in ms, from classification on (0: none): no restart that would end past it; "
        "the estimate's `stop` says when it cut the search",
        "ga_max_frame_ms");
    s.rebuilds = false;
    v.push_back(s);
  }
  {
    ParamSpec s = integer<std::uint64_t>(
        "ga.seed", [](P& p) -> std::uint64_t& { return p.ga.seed; }, 0, 0, "same inputs + same seed = same pose");
    s.bounded = false;
    s.numbers = nullptr;
    v.push_back(s);
  }

  v.push_back(choice(
      "search.mode",
      [](const P& p) { return std::string(p.search_mode == SearchSpace::Mode::Box ? "box" : "frustum"); },
      [](P& p, const std::string& v)
      { p.search_mode = v == "box" ? SearchSpace::Mode::Box : SearchSpace::Mode::Frustum; },
      {"frustum", "box"}, "frustum: the x, y genes are x/z, y/z over the left image; box: metres"));
  v.push_back(range(
      "search.z_range", [](P& p) -> double& { return p.z_min; }, [](P& p) -> double& { return p.z_max; }, 0.001, 100,
      "depth of the object origin, metres"));
  v.push_back(range(
      "search.x_range", [](P& p) -> double& { return p.x_min; }, [](P& p) -> double& { return p.x_max; }, -100, 100,
      "box mode only, metres"));
  v.push_back(range(
      "search.y_range", [](P& p) -> double& { return p.y_min; }, [](P& p) -> double& { return p.y_max; }, -100, 100,
      "box mode only, metres"));
  v.push_back(real(
      "search.max_n", [](P& p) -> double& { return p.n_max; }, 1e-6, 1,
      "|n1|, |n2|, |n3| <= max_n; 1.0 = any orientation"));
  {
    ParamSpec s;
    s.path = "search.dilation_px";
    s.type = "int list";
    s.min = 0;
    s.max = 100;
    s.bounded = true;
    s.description = "coarse-to-fine label dilation per level, pixels; must end with 0";
    s.read = [](P& p, const YAML::Node& n, const std::string& src)
    {
      if (!n.IsSequence() || n.size() == 0 || n.size() > 16)
      {
        throw ConfigError(src + ": field 'search.dilation_px' must be a list of 1 to 16 integers");
      }
      p.dilation_px.clear();
      for (std::size_t i = 0; i < n.size(); ++i)
      {
        p.dilation_px.push_back(
            yaml_util::as<int>(n[i], src, "search.dilation_px[" + std::to_string(i) + "]", "an integer (pixels)"));
      }
    };
    s.show = [](const P& p)
    {
      std::string out = "[";
      for (std::size_t i = 0; i < p.dilation_px.size(); ++i)
      {
        out += (i ? ", " : "") + std::to_string(p.dilation_px[i]);
      }
      return out + "]";
    };
    s.numbers = [](const P& p) { return std::vector<double>(p.dilation_px.begin(), p.dilation_px.end()); };
    v.push_back(s);
  }

  v.push_back(integer<int>(
      "search.blob_seeds", [](P& p) -> int& { return p.blob_seeds; }, 0, 1000,
      "poses from the colour blobs (paired across the images, triangulated, aligned to the model) put into a cold "
      "search's first population (twice as many where none holds and both outline searches run); 0: a random "
      "start, as in the paper"));
  v.push_back(boolean(
      "search.seed_stop", [](P& p) -> bool& { return p.seed_stop; },
      "a cold search ends at its best blob pose, refined, without the GA (stop `seed`) when that pose fits every "
      "sphere in both images, reaches search.seed_stop_fitness and no other blob pose far from it reaches "
      "min_fitness; such a pose that is valid but below search.seed_stop_fitness ends the search when the GA's "
      "first attempt ends on it again (stop `agreement`); off: the GA always runs, restarting until the stop "
      "fitness or a restart agrees"));
  v.push_back(real(
      "search.seed_stop_fitness", [](P& p) -> double& { return p.seed_stop_fitness; }, -0.5, 0.5,
      "the fitness from which search.seed_stop ends a search at a complete, unrivalled blob pose without the GA "
      "(real backgrounds, shading and JPEG keep a real image's best fitness below a render's; ga.stop_fitness, "
      "0.47, makes the GA confirm every pose below it)"));

  v.push_back(boolean(
      "colors.adapt", [](P& p) -> bool& { return p.colors.adapt; },
      "the hue windows follow the light: on confident frames each turns (its width kept) by a smoothed share of the "
      "drift of its balls' hue since the first confident frame; back to the model's when the target is lost"));
  v.push_back(real(
      "colors.adapt_rate", [](P& p) -> double& { return p.colors.adapt_rate; }, 0.001, 1,
      "share of the measured hue drift taken per confident frame"));
  v.push_back(real(
      "colors.adapt_max_deg", [](P& p) -> double& { return p.colors.adapt_max_deg; }, 0, 90,
      "largest turn of a window from the model's, degrees"));

  v.push_back(boolean(
      "tracking.enabled", [](P& p) -> bool& { return p.tracking.enabled; },
      "carry the population from frame to frame (video); `estimate` sets it from --track", "tracking_enabled"));
  v.push_back(integer<int>(
      "tracking.generations", [](P& p) -> int& { return p.tracking.generations; }, 1, 1000,
      "generations per tracked frame", "tracking_generations"));
  v.push_back(real(
      "tracking.position_window_m", [](P& p) -> double& { return p.tracking.position_window_m; }, 1e-4, 10,
      "search box half-width around the last pose, metres"));
  v.push_back(real(
      "tracking.rotation_window", [](P& p) -> double& { return p.tracking.rotation_window; }, 1e-4, 2,
      "half-width of n1, n2, n3 around the last pose"));

  v.push_back(boolean(
      "refine.enabled", [](P& p) -> bool& { return p.refine.enabled; },
      "sub-pixel refinement after the GA (blob centres + reprojection fit in both images); on, a pose it cannot fit is "
      "not valid",
      "refine_enabled"));
  v.push_back(integer<int>(
      "refine.iterations", [](P& p) -> int& { return p.refine.iterations; }, 1, 100,
      "refinement passes: the blobs' centroids, the last one (with refine.edges) the outlines' edges"));
  v.push_back(boolean(
      "refine.edges", [](P& p) -> bool& { return p.refine.edges; },
      "locate each ball by its outline's sub-pixel colour edges (off: by its blob's centroid, biased by shading "
      "and blur)"));
  v.push_back(real(
      "refine.window_scale", [](P& p) -> double& { return p.refine.window_scale; }, 1.0, 10,
      "blob search window, projected sphere radii (> 1)"));
  v.push_back(real(
      "refine.min_area_ratio", [](P& p) -> double& { return p.refine.min_area_ratio; }, 0, 10,
      "blob pixels / predicted ellipse area accepted per sphere"));
  v.push_back(real(
      "refine.max_area_ratio", [](P& p) -> double& { return p.refine.max_area_ratio; }, 0, 100,
      "upper bound of that ratio (> min_area_ratio)"));
  v.push_back(real(
      "refine.max_residual_m", [](P& p) -> double& { return p.refine.max_residual_m; }, 0, 1,
      "a sphere whose centre misses the fit by more (across the line of sight, either image) is dropped and the fit "
      "redone"));
  v.push_back(real(
      "refine.fitness_tolerance", [](P& p) -> double& { return p.refine.fitness_tolerance; }, 0, 1,
      "refined pose kept unless its fitness drops by more than this"));

  v.push_back(integer<int>(
      "occlusion.min_spheres", [](P& p) -> int& { return p.occlusion.min_spheres; }, 0, 64,
      "a pose below min_fitness is still valid when the refinement's fit kept this many spheres (with refinement "
      "off: this many seen in both images), as when a box or pole hides part of the marker, once the search "
      "settled on it (a whole GA attempt, or a blob stage ga.max_frame_ms did not cut; else min_fitness alone); 0: "
      "min_fitness alone decides"));
  v.push_back(real(
      "occlusion.min_fitness", [](P& p) -> double& { return p.occlusion.min_fitness; }, -0.5, 0.5,
      "...with at least this fitness"));
  v.push_back(real(
      "occlusion.min_inner_share", [](P& p) -> double& { return p.occlusion.min_inner_share; }, 0, 1,
      "refinement off: a sphere is seen in an image when this share of its inner points has its colour..."));
  v.push_back(real(
      "occlusion.max_outer_share", [](P& p) -> double& { return p.occlusion.max_outer_share; }, 0, 1,
      "...and at most this share of its background ring"));
  v.push_back(real(
      "occlusion.min_outline_support", [](P& p) -> double& { return p.occlusion.min_outline_support; }, 0, 2,
      "a kept sphere merged with background of its colour (a same-hue card behind it, located by its outline "
      "alone) counts towards min_spheres when every kept sphere's outline stands out this clearly in both images: "
      "its inner points' share of its colour times the mean colour step across its outline, 0-1 (docs/method.md); "
      "above 1: never"));

  const auto node = [&](ParamSpec s)
  {
    s.node_only = true;
    s.rebuilds = false;
    v.push_back(s);
  };
  node(text(
      "model", [](P& p) -> std::string& { return p.node.model; }, {},
      "object model YAML; empty: the package's config/model_4ball.yaml"));
  {
    ParamSpec s;
    s.path = "models";
    s.type = "string list";
    s.description =
        "several object model YAMLs found on one stream (one classification for all): each model's topics and "
        "services move under ~<frame_id>/, its tf child is its frame_id; empty: ~model alone (docs/several-models.md)";
    s.read = [](P& p, const YAML::Node& n, const std::string& src)
    {
      if (!n.IsSequence() || n.size() > 8)
      {
        throw ConfigError(src + ": field 'models' must be a list of at most 8 model file paths");
      }
      p.node.models.clear();
      for (std::size_t i = 0; i < n.size(); ++i)
      {
        const std::string f = "models[" + std::to_string(i) + "]";
        p.node.models.push_back(yaml_util::as<std::string>(n[i], src, f, "a model file path"));
        if (p.node.models.back().empty())
        {
          throw ConfigError(src + ": field '" + f + "' is empty; expected a model file path");
        }
      }
    };
    s.show = [](const P& p)
    {
      std::string out = "[";
      for (std::size_t i = 0; i < p.node.models.size(); ++i)
      {
        out += (i ? ", " : "") + p.node.models[i];
      }
      return out + "]";
    };
    s.node_only = true;
    s.rebuilds = false;
    v.push_back(s);
  }
  node(text(
      "colors_file", [](P& p) -> std::string& { return p.node.colors_file; }, {},
      "where ~calibrate_colors and ~save_colors write the model with its colours (atomically; never through a "
      "symlink or over a file this package did not write), loaded at start when set and present; empty: written "
      "to $ROS_HOME/stereo_ga_pose_model.yaml (ROS_HOME defaults to ~/.ros) and not loaded"));
  node(boolean(
      "publish_tf", [](P& p) -> bool& { return p.node.publish_tf; }, "broadcast the pose on tf", "publish_tf"));
  node(text(
      "frame_id", [](P& p) -> std::string& { return p.node.frame_id; }, {},
      "overrides the image header's frame_id when not empty"));
  node(text(
      "child_frame_id", [](P& p) -> std::string& { return p.node.child_frame_id; }, {},
      "tf child frame; empty: the model's frame_id"));
  node(choice(
      "input", [](const P& p) { return p.node.input; }, [](P& p, const std::string& v) { p.node.input = v; },
      {"rectified", "raw"},
      "rectified: image_rect* projected through P, the pose turned into the camera frame by R; raw: image_raw "
      "projected through each camera's K and D (no rectification pass)"));
  node(choice(
      "extrinsics", [](const P& p) { return p.node.extrinsics; },
      [](P& p, const std::string& v) { p.node.extrinsics = v; }, {"camera_info", "tf"},
      "input raw: the right camera's pose from the stereo calibration (camera_info R and P) or from tf between "
      "the two optical frames at the image stamp (verging or pan-tilt heads)"));
  node(integer<int>(
      "queue_size", [](P& p) -> int& { return p.node.queue_size; }, 1, 1000,
      "subscriber and synchronizer queue length; behind stereo_image_proc keep 5-10 (docs/real-cameras.md: "
      "Synchronization)"));
  node(boolean(
      "approximate_sync", [](P& p) -> bool& { return p.node.approximate_sync; },
      "ApproximateTime instead of ExactTime stereo sync"));
  node(boolean(
      "tcp_nodelay", [](P& p) -> bool& { return p.node.tcp_nodelay; },
      "TCP_NODELAY on the subscriptions (no Nagle delay for camera_info)"));
  node(text(
      "image_transport", [](P& p) -> std::string& { return p.node.image_transport; }, {},
      "raw, or sgp_compressed (the package's JPEG/PNG decoder) or compressed (image_transport_plugins)"));
  node(real(
      "debug_image_rate", [](P& p) -> double& { return p.node.debug_image_rate; }, 0, 1000,
      "Hz: the most ~debug_image overlays a second, drawn on their own thread after the pose is out (0: as many "
      "as that thread draws)"));
  node(real(
      "expected_rate", [](P& p) -> double& { return p.node.expected_rate; }, 0, 10000,
      "Hz: the camera's frame rate, which diagnostics hold the processed rate to (0: the rate the left images "
      "arrive at)"));
  return v;
}
}  // namespace

const std::vector<ParamSpec>& parameterSchema()
{
  static const std::vector<ParamSpec> schema = build();
  return schema;
}

const ParamSpec& paramSpec(const std::string& path)
{
  for (const auto& s : parameterSchema())
  {
    if (s.path == path)
    {
      return s;
    }
  }
  throw std::out_of_range("no parameter '" + path + "' in the schema");
}

void checkSchemaBounds(const EstimatorParams& p, const std::string& src, const std::string& prefix)
{
  for (const auto& s : parameterSchema())
  {
    if (!s.bounded || !s.numbers || s.path.compare(0, prefix.size(), prefix) != 0)
    {
      continue;
    }
    for (double v : s.numbers(p))
    {
      if (!(v >= s.min && v <= s.max))
      {
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s: field '%s' must be in [%g, %g], got %.10g", src.c_str(), s.path.c_str(),
                      s.min, s.max, v);
        throw ConfigError(buf);
      }
    }
  }
}

const std::vector<RenamedParam>& renamedParameters()
{
  static const std::vector<RenamedParam> r = {
      {"population", "ga.population", "ga_population"},
      {"generations", "ga.generations", "ga_generations"},
      {"mutation_rate", "ga.mutation_rate", "ga_mutation_rate"},
      {"crossover_rate", "ga.crossover_rate", "ga_crossover_rate"},
      {"max_restarts", "ga.max_restarts", "ga_max_restarts"},
      {"tracking", "tracking.enabled", "tracking_enabled"},
      {"refine", "refine.enabled", "refine_enabled"},
  };
  return r;
}

std::string parameterTableMarkdown()
{
  const EstimatorParams defaults;
  std::ostringstream out;
  out << "| parameter | type | default | range | live (dynamic_reconfigure) | description |\n";
  out << "|---|---|---|---|---|---|\n";
  for (const auto& s : parameterSchema())
  {
    std::string range;
    if (s.bounded)
    {
      range = "[" + (s.type == "double" || s.type == "range" ? num(s.min) : std::to_string(static_cast<long>(s.min))) +
              ", " + (s.type == "double" || s.type == "range" ? num(s.max) : std::to_string(static_cast<long>(s.max))) +
              "]";
    }
    for (const auto& c : s.choices)
    {
      range += (range.empty() ? "" : " \\| ") + c;
    }
    std::string live = s.reconfigure.empty() ? "no" : "`" + s.reconfigure + "`";
    if (!s.reconfigure.empty() && !s.rebuilds)
    {
      live += " (no restart of the search)";
    }
    std::string path = s.path;
    for (auto& ch : path)
    {
      ch = ch == '.' ? '/' : ch;
    }
    out << "| `~" << path << "` | " << s.type << " | `" << s.show(defaults) << "` | " << range << " | " << live << " | "
        << (s.node_only ? "(node) " : "") << s.description << " |\n";
  }
  return out.str();
}

}  // namespace stereo_ga_pose
