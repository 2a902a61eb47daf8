// Every setting of the estimator and of the ROS node, as plain structs whose initializers are the one
// definition of the defaults. Names, ranges, descriptions and the YAML/rosparam loader come from the schema
// (core/param_schema.h); nothing else parses or checks them.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "stereo_ga_pose/core/backend_options.h"
#include "stereo_ga_pose/core/color_adaptation.h"
#include "stereo_ga_pose/core/genetic_search.h"
#include "stereo_ga_pose/core/refinement.h"

namespace stereo_ga_pose
{
struct TrackingParams
{
  /// Carry the population from frame to frame (video). Off by default: independent pairs stay independent.
  /// The node's config/stereo_ga_pose.yaml turns it on; the `estimate` CLI sets it from --track.
  bool enabled = false;
  int generations = 8;              // per tracked frame
  double position_window_m = 0.04;  // search box half-width around the last estimate
  double rotation_window = 0.12;    // half-width for each of n1, n2, n3
};

/// When a pose below min_fitness is still valid: part of the marker hidden (a box, a pole across two balls, a
/// ball outside one view) costs fitness, but the balls that are seen still agree with the model.
struct OcclusionParams
{
  /// A pose below min_fitness is also valid when the refinement's fit kept at least this many spheres (each found
  /// in both images where one rigid pose reprojects it); with refinement off, when this many are each seen in
  /// both images. 0: min_fitness alone decides.
  int min_spheres = 3;
  double min_fitness = 0.2;      // ...and its fitness reaches this
  double min_inner_share = 0.3;  // refinement off: seen in an image when this share of its inner points has its colour
  double max_outer_share = 0.2;  // ...and at most this share of its ring
  /// A sphere kept by the fit but merged with background of its colour (located by its outline alone) counts
  /// towards min_spheres when every kept sphere's outline support reaches this in both images (above 1: never).
  double min_outline_support = 0.5;
};

/// Settings only the ROS node reads; kept in the same schema so that one file and one `rosparam dump`
/// describe a node completely. The estimator ignores them.
struct NodeParams
{
  std::string model;                // object model YAML; empty: the package's config/model_4ball.yaml
  std::vector<std::string> models;  // several object models on one stream (then `model` must be empty)
  std::string colors_file;          // ~calibrate_colors writes here; empty: $ROS_HOME/stereo_ga_pose_model.yaml
  bool publish_tf = true;
  std::string frame_id;                    // overrides the image header's frame_id when not empty
  std::string child_frame_id;              // tf child frame; empty: the model's frame_id
  std::string input = "rectified";         // rectified: image_rect* through P; raw: image_raw through K and D
  std::string extrinsics = "camera_info";  // raw input: the right camera's pose from camera_info R, P, or tf
  int queue_size = 10;  // behind stereo_image_proc the camera_info arrives well before the rectified image
  bool approximate_sync = false;
  bool tcp_nodelay = true;
  std::string image_transport = "raw";
  double debug_image_rate = 10.0;  // Hz, the most ~debug_image overlays a second (0: every frame the drawer takes)
  double expected_rate = 0.0;      // Hz, the camera's frame rate for diagnostics (0: the rate the images arrive at)
};

struct EstimatorParams
{
  std::string backend = "cpu";
  int threads = 0;  // CPU threads for the fitness (0 = all cores); results do not depend on it
  OpenClOptions opencl;
  XrtOptions xrt;
  double min_fitness = 0.35;
  GaParams ga;
  SearchSpace::Mode search_mode = SearchSpace::Mode::Frustum;
  double z_min = 0.3, z_max = 2.0;
  double x_min = -1.0, x_max = 1.0, y_min = -1.0, y_max = 1.0;  // Box mode only, metres
  double n_max = 1.0;                                           // |n_i| <= n_max (1: any orientation)
  /// Coarse-to-fine levels of a cold search: label dilation in pixels per level, the generations split
  /// evenly between them, the population carried from level to level; the last level must be 0 (the
  /// paper's exact fitness). {0} is the paper's single level.
  std::vector<int> dilation_px{12, 4, 0};
  /// Poses from the colour blobs (core/blob_seeds.h) put into a cold search's first population: at most this many
  /// (0: none, the paper's random start).
  int blob_seeds = 8;
  /// A cold search whose best blob pose, refined, is complete (every sphere fitted in both images by one rigid
  /// pose), reaches seed_stop_fitness and has no rival (no other blob pose far from it that reaches min_fitness)
  /// ends there without the GA (stop "seed"); complete, unrivalled and valid but below seed_stop_fitness, it ends
  /// the search when the GA's first attempt ends on it again (stop "agreement"). Off: the GA always runs.
  bool seed_stop = true;
  /// Real backgrounds, shading and JPEG keep a real image's best fitness below a render's: a complete and
  /// unrivalled fit of every ball at min_fitness explains it as well as the GA's confirmation would.
  double seed_stop_fitness = 0.35;
  TrackingParams tracking;
  RefineParams refine;
  OcclusionParams occlusion;
  ColorAdaptParams colors;  // colors.adapt: the hue windows follow the light (core/color_adaptation.h)
  NodeParams node;
  /// Where these parameters came from (file name or "parameters of /node"): errors found later name it.
  std::string source = "estimator parameters";

  static EstimatorParams paperPreset();
  /// Parses the parameter YAML shared with the ROS node (config/stereo_ga_pose.yaml, or a `rosparam dump` of
  /// the node); keys left out keep their defaults (or the preset's). Throws ConfigError naming the file and key.
  static EstimatorParams fromYamlString(const std::string& text, const std::string& source = "<string>");
  static EstimatorParams loadFile(const std::string& path);
  /// Ranges from the schema and the checks across fields. Throws ConfigError naming the field.
  void validate(const std::string& source) const;
  BackendOptions backendOptions() const { return {backend, threads, opencl, xrt}; }
  /// The lowest fitness a valid pose can have (min_fitness, or occlusion.min_fitness when that rule is on).
  double validityFloor() const
  {
    return occlusion.min_spheres > 0 ? std::min(min_fitness, occlusion.min_fitness) : min_fitness;
  }
};

}  // namespace stereo_ga_pose
