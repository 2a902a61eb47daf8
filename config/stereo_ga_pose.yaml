# stereo_ga_pose parameters: one file for the `estimate` CLI (--params) and the ROS node (rosparam load).
# Every key is optional; a key left out keeps the default shown here (the schema's, see
# docs/parameters.md; test_params checks this file against it). Units: metres, degrees only where a name
# says _deg. Unknown keys and sections are errors naming the closest known key (typos never silently keep a
# default); only image_transport's namespaces (debug_image, left, right) are left alone. A `rosparam dump` of a running node is a valid
# file too (dynamic_reconfigure's mirrors such as ga_population are ignored; ga/population counts).

# default | paper. `paper` starts from the paper's settings (40 individuals, 50 generations, one
# search level, no restarts, no refinement); keys below still override it.
preset: default

# Fitness backend: cpu (fast CPU path) | cpu_reference (the plainly correct yardstick) | hls_csim (the FPGA
# kernel's C++ on the host) | opencl | xrt | auto (XRT, else an OpenCL GPU/accelerator, else the CPU); the whole
# GA on the device, bit-identical to cpu: opencl_ga | xrt_ga | hls_ga_csim (its C simulation).
# A device that cannot start or fails while running falls back to cpu, with the reason logged once.
backend: cpu

opencl:
  platform: -1           # -1: the first platform with a matching device
  device_type: any       # any | gpu | accelerator | cpu
  kernel_dir: ""         # folder of sgp_fitness.cl; empty: the package's kernel/

xrt:
  device: 0              # XRT device index
  xclbin: ""             # built by kernel/Makefile (needs Vitis)
  kernel: sgp_fitness
  timeout_ms: 1000       # a run that takes longer is abandoned and the CPU takes over

# CPU threads scoring a population (0 = all cores; populations under 1024 stay on one thread).
threads: 0

# An estimate whose fitness (paper Eq. 3, range [-0.5, 0.5], 0.5 = perfect) is below this is
# reported not valid; in tracking mode the target is then lost and the next frame searches widely.
min_fitness: 0.35

ga:
  population: 100        # individuals
  generations: 60        # per cold search attempt, split evenly over search.dilation_px levels
  elite: 2               # best individuals copied unchanged into the next generation
  bits_per_gene: 14      # binary code length of each of x, y, z, n1, n2, n3
  crossover_rate: 0.8    # chance a child takes genes from a second high-fitness parent
  mutation_rate: 0.02    # chance per bit of a child to flip
  random_fraction: 0.1   # share of each generation replaced by random individuals
  anchor_rate: 0.5       # chance a child is its parent turned about one of the model's spheres
  anchor_max_angle_deg: 45.0  # largest such turn
  stop_fitness: 0.47     # a run stops once its best reaches this
  max_restarts: 6        # cold runs ending below stop_fitness start again (best run wins)
  agreement_m: 0.003     # stop restarting once a restart finds the best attempt's pose again (0: never)
  max_frame_ms: 15.0     # search budget per frame (0: none); no restart that would end past it
  seed: 1                # same inputs + same seed = same pose

search:
  mode: frustum          # frustum: x, y genes are x/z, y/z over the left image; box: metres
  z_range: [0.3, 2.0]    # depth of the object origin, metres
  x_range: [-1.0, 1.0]   # box mode only, metres
  y_range: [-1.0, 1.0]   # box mode only, metres
  max_n: 1.0             # |n1|, |n2|, |n3| <= max_n; 1.0 = any orientation
  dilation_px: [12, 4, 0]  # coarse-to-fine label dilation per level, pixels; must end with 0
  blob_seeds: 8          # poses from the colour blobs in a cold search's first population (0: random, the paper's)
  seed_stop: true        # end a cold search at a refined blob pose that fits every sphere and reaches
                         # seed_stop_fitness unrivalled, without the GA (stop "seed"); below it but
                         # valid, once the GA's first attempt ends on it again
  seed_stop_fitness: 0.35  # 0.47 (ga.stop_fitness) has the GA confirm every pose below it

colors:
  adapt: false           # the hue windows follow the light (turned by a smoothed share of the balls' hue drift)
  adapt_rate: 0.2        # share of the measured hue drift taken per confident frame
  adapt_max_deg: 30.0    # largest turn of a window from the model's, degrees

tracking:
  enabled: true          # carry the population from frame to frame: on for the node's video (the schema
                         # default is off; the `estimate` CLI decides by --track)
  generations: 8         # generations per tracked frame
  position_window_m: 0.04  # search box half-width around the last pose, metres
  rotation_window: 0.12  # half-width of n1, n2, n3 around the last pose

refine:
  enabled: true          # sub-pixel refinement after the GA (blob centres + reprojection fit in both images)
  iterations: 2          # refinement passes: the blobs' centroids, then (with edges) the outlines' edges
  edges: true            # locate each ball by its outline's sub-pixel colour edges (off: by its blob's centroid)
  window_scale: 1.6      # blob search window, projected sphere radii
  min_area_ratio: 0.25   # blob pixels / predicted ellipse area accepted per sphere (a pole leaves ~0.4)
  max_area_ratio: 1.5
  max_residual_m: 0.002  # a sphere whose centre misses the fit by more (across the line of sight) is dropped
  fitness_tolerance: 0.02  # refined pose kept unless its fitness drops by more than this

occlusion:                 # a pose below min_fitness is still valid when part of the marker is hidden, if:
  min_spheres: 3           # the refinement's fit kept this many spheres (refinement off: seen in both images) (0: off)
  min_fitness: 0.2         # and its fitness reaches this
  min_inner_share: 0.3     # seen (refinement off): this share of a sphere's inner points has its colour
  max_outer_share: 0.2     # and at most this share of its background ring
  min_outline_support: 0.5  # a ball merged with same-hue background counts if every ball's outline is this clear

# ROS node only (the estimate CLI ignores these).
model: ""                # object model YAML; empty: the package's config/model_4ball.yaml
models: []               # several model YAMLs on one stream instead (docs/several-models.md): each model's
                         # topics under ~<frame_id>/, e.g. [/path/model_tool.yaml, /path/model_4ball.yaml]
colors_file: ""          # the colour services save the model here; loaded at start when set and present
                         # empty: saved to $ROS_HOME/stereo_ga_pose_model.yaml, never loaded
publish_tf: true         # broadcast the pose on tf
frame_id: ""             # overrides the image header's frame_id when not empty
child_frame_id: ""       # tf child frame; empty: the model's frame_id
input: rectified         # rectified: image_rect* through P (pose turned into the camera frame by R)
                         # raw: image_raw through each camera's K and D, no rectification pass
extrinsics: camera_info  # input raw: right camera pose from camera_info R and P, or tf (verging heads)
queue_size: 10           # subscriber and synchronizer queue length (5-10 behind stereo_image_proc)
approximate_sync: false  # ApproximateTime instead of ExactTime stereo sync
tcp_nodelay: true        # TCP_NODELAY on the subscriptions
image_transport: raw     # raw | compressed (image_transport_plugins', else this package's decoder) | sgp_compressed
debug_image_rate: 10.0   # Hz, the most ~debug_image overlays a second (0: as many as its thread draws)
expected_rate: 0.0       # Hz, the camera's frame rate diagnostics hold the processed rate to (0: the input's rate)
