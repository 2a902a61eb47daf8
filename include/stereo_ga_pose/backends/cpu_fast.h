// The fast CPU backend: the reference's arithmetic with a tight point loop: offsets in flat arrays, no
// per-point range test when a sphere's whole pattern is inside the image, and on x86-64 CPUs with AVX2 or
// AVX-512 the four spheres of a pose projected at once (double, the reference's operation order) and 8 / 16
// points scored per step (pointCoordinate's float arithmetic, a gather for the label bytes). The kernel is
// chosen at run time; all of them give the reference's counts bit for bit.
#pragma once

#include <memory>
#include <vector>

#include "stereo_ga_pose/backends/thread_pool.h"
#include "stereo_ga_pose/core/fitness_backend.h"
#include "stereo_ga_pose/core/simd_level.h"

namespace stereo_ga_pose
{
namespace simd
{
struct ProjectedQuad;
struct RawLanes;
}  // namespace simd

class CpuFastBackend : public FitnessBackend
{
 public:
  /// `threads`: workers for populations of at least kMinParallel (0 = all cores, 1 = this thread only).
  /// `kernel`: the point loop; a SIMD kernel the CPU lacks falls back to the best one it has.
  explicit CpuFastBackend(int threads = 0, SimdLevel kernel = SimdLevel::kBest);
  ~CpuFastBackend() override;
  /// Below this many poses a call stays on one thread: waking a worker costs more than it saves
  /// (docs/performance.md, the population rows).
  static constexpr std::size_t kMinParallel = 1024;
  std::string name() const override { return "cpu"; }
  bool projectsRawCameras() const override { return true; }
  void configure(const EvaluationSetup& setup) override;
  void upload(const LabelImage& left, const LabelImage& right) override;
  void evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts) override;

  /// Counts of one pose, as `evaluate` computes them.
  StereoCounts countOne(const Pose& pose) const;
  /// The kernel in use (never kBest).
  SimdLevel kernel() const { return kernel_; }

 private:
  /// The spheres of `pose` in both cameras: 2 x groups-of-four quads, camera-major.
  void project(const Pose& pose, simd::ProjectedQuad* pq) const;
  StereoCounts score(const simd::ProjectedQuad* pq) const;
  /// Fills a projected quad's float copies and kinds (the AVX-512 projection does it in its own lanes).
  void finish(int cam, simd::ProjectedQuad* q) const;
  /// The w - 2, h - 2 rows of cam_lanes_ from the current labels.
  void laneBounds();

  EvaluationSetup setup_;
  SimdLevel kernel_ = SimdLevel::kScalar;
  bool raw_avx2_ = false;  // AVX2 kernel and FMA: raw patterns inside the image through countRawInsideAvx2
  std::size_t n_in_ = 0, n_out_ = 0, n_padded_ = 0;
  // Inner then outer offsets, padded with zeros to a multiple of 16; the masks (one bit per offset, 16 per
  // word) say which are inner and which outer points, so a padded lane counts nowhere.
  std::vector<float> ox_, oy_;  // as pointCoordinate rounds them
  RawStencil stencil_;
  std::unique_ptr<simd::RawLanes> raw_lanes_;  // raw cameras, AVX-512: both lenses in lanes (with the labels' sizes)
  std::vector<std::uint16_t> in_mask_, out_mask_;
  std::vector<std::uint32_t> in_lanes_, out_lanes_;  // the same masks a lane (all ones) per offset: NEON
  std::vector<double> quads_;                        // per group of four spheres: x[4], y[4], z[4], radius[4]
  double cam_geometry_[2][17] = {};                  // term matrix (12), optical centre (3), radius scales (2)
  std::vector<std::uint8_t> sphere_bits_;            // colour bit of each sphere
  // P, optical centre (from the rig) and w - 2, h - 2 (from the uploaded labels) as 17 rows of 8 lanes
  // (left x4, right x4), for the AVX-512 projection.
  std::vector<double> cam_lanes_;
  double max_ox_ = 0.0, max_oy_ = 0.0;  // largest |offset| of any point, for the in-image shortcut
  cv::Mat labels_[2];                   // continuous CV_8UC1
  ThreadPool pool_;
};

}  // namespace stereo_ga_pose
