# One estimate of stereo_ga_pose per synchronized stereo pair (published on ~estimate, valid or not).
std_msgs/Header header        # stamp and frame_id of the left image
bool valid                    # fitness >= min_fitness; only then are ~pose and tf published
bool tracking                 # this frame ran the tracking search (population carried over)
float64 fitness               # paper Eq. 3, [-0.5, 0.5], 0.5 = perfect match
int32 generations             # GA generations run for this frame
int32 attempts                # cold search: GA runs (0: it ended at its blob pose); tracked: 1
string stop                   # why the search ended: seed (the refined blob pose, no GA), stop_fitness,
                              # agreement, restarts, fitness_bound, no_blobs (no blob pose, no restart), budget
                              # (ga.max_frame_ms cut it) or generations (a tracked frame)
float64 compute_ms            # decoded images to pose
float64 classify_ms
float64 search_ms
float64 refine_ms
string backend                # fitness backend in use
geometry_msgs/Pose pose       # T_camera_object (also when not valid: the best candidate, for debugging)
string error                  # why this frame gave no estimate (bad input), empty otherwise
